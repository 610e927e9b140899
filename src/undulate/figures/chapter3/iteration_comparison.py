"""Fig 3.10 against Fig 3.8: the errors without Picard iteration against those with it, at the same
(Δt, N, k), and what the heading says of them beside §3.5.2."""

from __future__ import annotations

import numpy as np

from .common import median_newton_per_step

#: the iterated runs' median Newton solves per step up to which one step counts as converging
ONE_STEP_NEWTON = 1.5
#: Fig 3.10's errors count as Fig 3.8's when their median relative difference is below this
SAME_ERRORS = 0.01


def against_iterated(an_all, sweep) -> dict:
    """Fig 3.10's errors against Fig 3.8's at the same (Δt, N, k) on both lines: the median and the largest
    relative difference (with where it is), and the median Newton solves per step of the iterated runs."""
    if "iterate" not in an_all.dims or set(an_all["iterate"].values.tolist()) != {0, 1}:
        return {}
    dt, N, k = an_all["dt"].values, an_all["N"].values, an_all["k_point"].values
    slices = {flag: an_all.sel(iterate=flag) for flag in (0, 1)}
    drawn = {
        flag: (sl["on_time_line"].values.astype(bool) | sl["on_space_line"].values.astype(bool))
        & ~sl["failed"].values.astype(bool)
        for flag, sl in slices.items()
    }
    pairs = []
    for i in np.flatnonzero(drawn[0]):
        j = np.flatnonzero(drawn[1] & (dt == dt[i]) & (N == N[i]) & (k == k[i]))
        if not len(j):
            continue
        for m in an_all["quantity"].values:
            e0 = float(slices[0]["error"].sel(quantity=m).values[i])
            e1 = float(slices[1]["error"].sel(quantity=m).values[j[0]])
            if e0 > 0 and e1 > 0:
                pairs.append((e0 / e1, str(m), int(k[i]), int(N[i]), float(dt[i])))
    if not pairs:
        return {}
    ratios = np.array([p[0] for p in pairs])
    worst = pairs[int(np.argmax(np.abs(np.log(ratios))))]
    out = {
        "n_pairs": len(pairs),
        "median_ratio": float(np.median(ratios)),
        "median_relative_difference": float(np.median(np.abs(ratios - 1.0))),
        "largest_ratio": {"ratio": worst[0], "quantity": worst[1], "k": worst[2], "N": worst[3], "dt": worst[4]},
    }
    it, failed = an_all["point_iterate"].values.astype(bool), an_all["runtime_failed"].values.astype(bool)
    newton = median_newton_per_step(sweep, it, failed).get("iterate")
    if newton is not None:
        out["median_newton_per_iterated_step"] = newton
    return out


def against_iterated_text(against: dict) -> str:
    """Fig 3.10's heading line: its errors against Fig 3.8's, beside §3.5.2's statement that skipping the
    iteration needs a smaller Δt, and the reason when they agree: one Newton step already converges (the
    iterated runs take a median of at most :data:`ONE_STEP_NEWTON` solves per step; where, Fig 3.9)."""
    worst = against["largest_ratio"]["ratio"]
    if against["median_relative_difference"] > SAME_ERRORS:
        return (
            f"errors a median {against['median_ratio']:.2f}× Fig 3.8's (largest {worst:.2f}×); "
            "§3.5.2: skipping the iteration needs a smaller Δt"
        )
    text = (
        f"errors as in Fig 3.8 (median difference {100 * against['median_relative_difference']:.1g} %, largest "
        f"{worst:.2f}×): unlike §3.5.2, no smaller Δt needed"
    )
    newton = against.get("median_newton_per_iterated_step")
    if newton is not None and newton <= ONE_STEP_NEWTON:
        text += "; one Newton step converges (Fig 3.9)"
    return text
