"""Wall-clock benchmark of the simulator (prints numbers; not a test).

Cases (five periods each):
  showcase      single run at the default discretisation (N=129, Δt=0.01, k=4, iterated)
  showcase-lin  the same with the thesis's single linearised step per time step (iterate=False)
  ...tol=1e-9   the same with a 100x tighter Newton tolerance than the default 1e-7
  batch-B       B sweep points (a log-spaced in [1e-2, 1e4], b = 0.01) advanced together
  thesis        the thesis's discretisation N=750, Δt=1e-3, k=3, linearised and iterated
  x 2 processes the batch-64 case in two processes at once (does the second core add throughput?)
Each timing is the median of --repeats runs; the accuracy column is |U − U_ref|/U_ref and
|W − W_ref|/W_ref of the showcase against a refined reference (N=513, Δt=1/800, k=4).
Usage: python benchmarks/speed.py [--repeats 3] [--skip-thesis]
"""

import argparse
import multiprocessing
import statistics
import time

import numpy as np

from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch


def timed(params, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        results = simulate_batch(params)
        times.append(time.perf_counter() - start)
    return statistics.median(times) / len(params), min(times) / len(params), results


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-thesis", action="store_true")
    args = parser.parse_args()

    ref = simulate_batch([make_parameters("showcase", N=513, dt=1 / 800, k=4)])[0]

    def accuracy(r):
        return f"eU={abs(r.U - ref.U) / ref.U:.1e} eW={abs(r.W - ref.W) / ref.W:.1e}"

    print(f"{'case':34s} {'median s/sim':>12s} {'min s/sim':>10s}  accuracy vs reference")
    cases = [
        ("showcase (N=129, dt=0.01, k=4)", [make_parameters("showcase")]),
        ("showcase newton_tol=1e-9", [make_parameters("showcase", newton_tol=1e-9)]),
        ("showcase-lin (iterate=False)", [make_parameters("showcase", iterate=False)]),
    ]
    for batch in (8, 32, 64):
        a = np.logspace(-2, 4, batch)
        cases.append((f"batch-{batch} (a sweep, b=0.01)", [make_parameters(a=x, b=0.01) for x in a]))
    sweep = np.logspace(-2, 4, 64)
    cases.append(("batch-64 linearised", [make_parameters(a=x, b=0.01, iterate=False) for x in sweep]))
    cases.append(("batch-64 newton_tol=1e-9", [make_parameters(a=x, b=0.01, newton_tol=1e-9) for x in sweep]))
    if not args.skip_thesis:
        cases.append(
            ("thesis (N=750, dt=1e-3, k=3, lin)", [make_parameters("showcase", N=750, dt=1e-3, k=3, iterate=False)])
        )
        cases.append(("thesis (N=750, dt=1e-3, k=3, iter)", [make_parameters("showcase", N=750, dt=1e-3, k=3)]))
    parallel_params = [make_parameters(a=x, b=0.01) for x in sweep]
    by_name = {}
    for name, params in cases:
        repeats = 1 if "thesis" in name else args.repeats
        median, best, results = timed(params, repeats)
        by_name[name] = results
        acc = (
            accuracy(results[0])
            if params[0].physical is not None
            else f"{sum(r.status == 'ok' for r in results)}/{len(results)} ok"
        )
        print(f"{name:34s} {median:12.3f} {best:10.3f}  {acc}", flush=True)
    loose, tight = by_name["batch-64 (a sweep, b=0.01)"], by_name["batch-64 newton_tol=1e-9"]
    print(
        f"{'':34s} default tol 1e-7 vs 1e-9 on batch-64: max rel. difference "
        f"U {max(abs(x.U - y.U) / y.U for x, y in zip(loose, tight)):.1e}, "
        f"W {max(abs(x.W - y.W) / y.W for x, y in zip(loose, tight)):.1e}"
    )
    # does the second core add throughput?  the same batch in two processes at once
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_batch_seconds, [parallel_params[:4]] * 2)  # warm up the workers
        start = time.perf_counter()
        each = pool.map(_batch_seconds, [parallel_params] * 2)
        wall = time.perf_counter() - start
    print(
        f"{'batch-64 x 2 processes':34s} {max(each) / len(parallel_params):12.3f} {'':10s}  "
        f"per process; throughput {2 * len(parallel_params) / wall:.1f} sims/s on 2 cores",
        flush=True,
    )


def _batch_seconds(params):
    start = time.perf_counter()
    simulate_batch(params)
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
