import sys
from pathlib import Path

# make tests/fake_solver.py importable (also by Snakemake job processes via PYTHONPATH)
TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))
