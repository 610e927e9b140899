"""The simulator against a previous release, in one run, alternating (prints numbers; not a test).

Each case runs in a fresh worker process per repetition, alternating this checkout (A) and the
previous release (B, a source tree given by --previous, e.g. a worktree of commit cb4c10c):

  showcase        the Fig 3.5 swimmer at the default numerics (N = 129, Δt = 0.01, k = 4, Newton), one run
  showcase-x64    the same point 64 times in one batch (time per run, in a process that has run one point)
  x64-pair        two such processes at once, as the pipeline's two jobs run: time per run over both
                  cores, 1 / (runs per second of the one + of the other)
  thesis          the thesis discretisation N = 750, Δt = 1e-3, k = 3, one linearised step per time step
  reference       the convergence study's reference numerics N = 1000, Δt = 1e-4, k = 5, Newton
                  (--reference-periods periods, default 1: the cost per period; the study runs 5)

For each case it prints the median and range over --repeats of the wall time of the simulate call
inside the worker (interpreter start-up and imports excluded; they are printed separately for the
single showcase, as are numba's one-time start in a process and the first call of a process, which
includes loading compiled code), the
ratio B/A of the medians, the numerics, and the accuracy: the largest relative difference of U and
W between A and B.

Usage: python benchmarks/solver_speed.py --previous /tmp/prev/src [--repeats 3] [--cases showcase,thesis]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent / "src"

CASES = {
    "showcase": ("default numerics N=129 dt=0.01 k=4 Newton, T=5", dict(), 1),
    "showcase-x64": ("default numerics N=129 dt=0.01 k=4 Newton, T=5, batch of 64", dict(), 64),
    "x64-pair": ("the x64 batch in two processes at once: time per run over both cores", dict(), 64),
    "thesis": ("thesis numerics N=750 dt=1e-3 k=3 linearised, T=5", dict(N=750, dt=1e-3, k=3, iterate=False), 1),
    "reference": ("reference numerics N=1000 dt=1e-4 k=5 Newton, T={periods}", dict(N=1000, dt=1e-4, k=5), 1),
}


def worker(case: str, periods: int) -> None:
    """Run one case in this process and print one JSON line."""
    start = time.perf_counter()
    from undulate.model.parameters import make_parameters
    from undulate.model.solver import simulate_batch

    imports = time.perf_counter() - start
    start = time.perf_counter()
    numba_start = _start_numba()
    numba_start = time.perf_counter() - start if numba_start else None
    _, overrides, batch = CASES[case]
    if case == "reference":
        overrides = dict(overrides, T=float(periods), dt_report=0.01)
    params = [make_parameters("showcase", **overrides)] * batch
    if batch > 1:  # the cost per run of a warm process: the batch after one run that loaded the code
        simulate_batch(params[:1])
    start, cpu = time.perf_counter(), time.process_time()
    results = simulate_batch(params)
    first = time.perf_counter() - start
    again = None
    if case == "showcase":  # a second call in the same process: what every later point of a job costs
        start = time.perf_counter()
        simulate_batch(params)
        again = time.perf_counter() - start
    print(
        json.dumps(
            {
                "imports": imports,
                "numba_start": numba_start,
                "first": first,
                "again": again,
                "cpu": time.process_time() - cpu,
                "U": [r.U for r in results],
                "W": [r.W for r in results],
                "batch": batch,
            }
        )
    )


def _start_numba() -> bool:
    """numba's one-time start in a process (its compiler and target, about 0.2 s), paid by the first
    compiled function the process calls, whichever it is: a tiny one of the time step's files here, so
    that the first simulation call measures loading the time step and running it.  False for a
    source tree without compiled code (the numpy solver of cb4c10c)."""
    try:
        import numpy as np

        from undulate.model.rod import frame_trig
    except ImportError:
        return False
    frame_trig(np.zeros(3), np.empty(1), np.empty(1))
    return True


def _worker(src: Path, case: str, periods: int) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(src), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    command = [sys.executable, __file__, "--worker", case, "--reference-periods", str(periods)]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _result(process: subprocess.Popen) -> dict:
    out, err = process.communicate()
    if process.returncode != 0:
        raise RuntimeError(f"worker failed:\n{err[-3000:]}")
    return json.loads(out.strip().splitlines()[-1])


def run(src: Path, case: str, periods: int) -> dict:
    if case == "x64-pair":
        both = [_result(p) for p in [_worker(src, "showcase-x64", periods) for _ in range(2)]]
        per_run = 1.0 / sum(r["batch"] / r["first"] for r in both)
        return {**both[0], "first": per_run * both[0]["batch"]}
    return _result(_worker(src, case, periods))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--previous", type=Path, help="src/ folder of the previous release")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--reference-periods", type=int, default=1)
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker, args.reference_periods)
        return
    if args.previous is None:
        parser.error("--previous is required (the src/ folder of the release to compare with)")
    # a first run of this checkout compiles and caches the time step; it is not timed
    run(HERE, "showcase", 1)
    print(
        f"{'case':14s} {'A median s/run':>15s} {'A range':>17s} {'B median s/run':>15s} {'B/A':>6s}  "
        f"{'max rel dU, dW':>16s}  numerics"
    )
    for case in args.cases.split(","):
        label, _, batch = CASES[case]
        samples = {"A": [], "B": []}
        for _ in range(args.repeats):
            for name, src in (("A", HERE), ("B", args.previous)):
                samples[name].append(run(src, case, args.reference_periods))
        a = [s["first"] / batch for s in samples["A"]]
        b = [s["first"] / batch for s in samples["B"]]
        last_a, last_b = samples["A"][-1], samples["B"][-1]
        dU = max(abs(x - y) / abs(y) for x, y in zip(last_a["U"], last_b["U"]))
        dW = max(abs(x - y) / abs(y) for x, y in zip(last_a["W"], last_b["W"]))
        ma, mb = statistics.median(a), statistics.median(b)
        print(
            f"{case:14s} {ma:15.4f} {min(a):8.4f}-{max(a):8.4f} {mb:15.4f} {mb / ma:6.1f}  {dU:7.1e}, {dW:7.1e}  "
            f"{label.format(periods=args.reference_periods)}"
        )
        if case == "showcase":
            for name in ("A", "B"):
                imports = statistics.median(s["imports"] for s in samples[name])
                again = statistics.median(s["again"] for s in samples[name])
                starts = [s["numba_start"] for s in samples[name] if s.get("numba_start") is not None]
                numba = f"numba's one-time start {statistics.median(starts):.3f} s, " if starts else ""
                print(
                    f"{'':14s} {name}: imports {imports:.3f} s, {numba}first call "
                    f"{statistics.median(a if name == 'A' else b):.4f} s (loading the compiled code and one run), "
                    f"a second call in the same process {again:.4f} s"
                )


if __name__ == "__main__":
    main()
