"""``python -m undulate.pipeline.catalogue table`` prints the README's output table;
``python -m undulate.pipeline.catalogue check <results_dir>`` exits 1 naming every missing or empty output."""

import sys
from pathlib import Path

from . import markdown_table, output_files


def main(argv: list[str]) -> int:
    if argv[:1] == ["table"]:
        print(markdown_table(), end="")
        return 0
    if len(argv) == 2 and argv[0] == "check":
        bad = [f for f in output_files(argv[1]) if not Path(f).is_file() or Path(f).stat().st_size == 0]
        for f in bad:
            print(f"missing or empty: {f}")
        print(f"{len(output_files(argv[1])) - len(bad)} of {len(output_files(argv[1]))} outputs present")
        return 1 if bad else 0
    print(__doc__, file=sys.stderr)
    return 2


sys.exit(main(sys.argv[1:]))
