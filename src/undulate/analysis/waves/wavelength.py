"""Wavelength λ(s): zero-curvature isolines of the last period, a smoothing spline t(s) and
λ = 1/(dt/ds), anterior mean up to s_cut (Eq. 4.6, D12, Fig 4.4, E15)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from scipy.interpolate import BSpline, splev, splrep
from scipy.spatial import cKDTree

from .conventions import (
    BODY_WINDOW,
    DIRECTION_SEPARATION,
    ISOLINE_EPS,
    ISOLINE_EPS_SPACING,
    MIN_ISOLINE_POINTS,
    MIN_ISOLINES,
    PERIOD,
    REVERSAL_FRACTION,
    ROUNDOFF_CURVATURE,
    S_CUT_CODE,
    S_TOL,
    SPLINE_RMS,
    ZERO_AMPLITUDE_FRACTION,
)
from .estimates import Wavelength, _Estimate
from .run import _as_run, _Missing, _profile, _Run, _window_mask
from .statistics import body_stats


def wavelength(
    ds,
    *,
    s_cut: float = S_CUT_CODE,
    window: tuple[float, float] = BODY_WINDOW,
    weighting: str = "trapezoid",
    spline_rms: float = SPLINE_RMS,
) -> Wavelength:
    """Wavelength λ(s) = 1 / (dt/ds) (L0) from the zero-curvature isolines of the last period.

    Steps (Fang-Yen's method as in §4.2, Fig 4.4): (i) zeros of κ in t at every node (linear
    interpolation between samples), with their crossing direction; (ii) isolines = connected
    components of the graph linking zeros of equal direction closer than eps = 0.1 in (s, t) (the code's
    DBSCAN eps, widened on coarse grids; a DBSCAN-like clustering on a cKDTree); components with fewer
    than 3 points are noise;
    (iii) alignment: each isoline is shifted by its mean time offset to the others, estimated jointly
    by least squares (t_p = τ(s_p) + o_isoline); (iv) cubic smoothing spline τ(s) through the
    node means (RMS scatter ``spline_rms`` periods); (v) λ = v / f with v = 1/τ' and f = 1.
    The anterior mean/std run over s ∈ [window[0], s_cut] (default 0.5, thesis code; 0.7 = text; docs/CHOICES.md E15).
    NaN with reason when dt/ds changes sign inside the averaged window [window[0], s_cut] (a reversal
    behind s_cut leaves λ̄ defined, §4.2) or fewer than 2 isolines survive.
    """
    try:
        run = _as_run(ds)
    except _Missing as err:
        return Wavelength(math.nan, math.nan, None, str(err), s_cut=s_cut)
    est = _wavelength(run, s_cut, window, weighting, spline_rms)
    zeros, tck = est.extra.get("zeros"), est.extra.get("tck")
    if zeros is not None:
        zeros = xr.Dataset({name: ("point", values) for name, values in zeros.items()})
        zeros["t"].attrs.update(units="1", long_name="time of zero curvature t / T")
        zeros["s"].attrs.update(units="1", long_name="body position s / L0")
    prof = None
    if est.values is not None:
        prof = _profile(est.values, run.s, "lam", "1", "wavelength λ / L0 = 1 / (dt/ds) of the zero-curvature isolines")
    return Wavelength(
        est.mean,
        est.std,
        prof,
        est.reason,
        zeros=zeros,
        spline=None if tck is None else BSpline(*tck),
        s_cut=s_cut,
        n_isolines=est.extra.get("n_iso", 0),
    )


def _zero_crossings(run: _Run, t_l: np.ndarray, k_l: np.ndarray, live: np.ndarray):
    """Step (i): the zero crossings of κ along t at each live node (a sample exactly zero counts once).

    Returns (t of each crossing, its node index, its direction +1 rising / −1 falling); empty if none.
    """
    a, b = k_l[:-1], k_l[1:]
    rising = (a < 0) & (b >= 0)
    falling = (a > 0) & (b <= 0)
    i, j = np.nonzero((rising | falling) & live[None, :])
    if len(i) == 0:
        return None, j, None
    tz = t_l[i] + (t_l[i + 1] - t_l[i]) * a[i, j] / (a[i, j] - b[i, j])
    direction = np.where(rising[i, j], 1.0, -1.0)
    return tz, j, direction


def _isoline_labels(run: _Run, tz: np.ndarray, j: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Steps (ii)–(iii): the isoline of each zero point (−1: none kept).

    Isolines are components of the graph linking points closer than eps in (s, t), rising and falling
    zeros apart; eps grows with the point spacing on coarse grids.  Only the isolines linked through
    shared nodes to the largest one are kept (the offsets need overlap).
    """
    pts = np.column_stack([run.s[j], tz, DIRECTION_SEPARATION * direction])
    n_p = len(pts)
    tree = cKDTree(pts)
    eps = ISOLINE_EPS
    if n_p > 1 and not _spacing_below(pts, ISOLINE_EPS / ISOLINE_EPS_SPACING):
        nearest = tree.query(pts, k=2)[0][:, 1]
        eps = max(ISOLINE_EPS, ISOLINE_EPS_SPACING * float(np.percentile(nearest, 90)))
    pairs = tree.query_pairs(r=eps, output_type="ndarray")
    label = _components(n_p, pairs[:, 0], pairs[:, 1])
    sizes = np.bincount(label)
    label = np.where(sizes[label] >= MIN_ISOLINE_POINTS, label, -1)
    return _overlapping_set(label, j)


def _reversal(tck, s_nodes: np.ndarray, s_cut: float, window: tuple[float, float]) -> str | None:
    """Why there is no wavelength if the wave speed reverses sign inside the anterior window, else None.

    The test runs on a fine grid inside [window[0], s_cut], the window λ̄ averages: §4.2 introduces the
    cutoff so that λ̄ exists despite a posterior reversal (docs/CHOICES.md, E15).
    """
    lo, hi = max(window[0], s_nodes[0]), min(s_cut, window[1], s_nodes[-1])
    if hi <= lo:
        return None
    fine = np.linspace(lo, hi, 201)
    d = splev(fine, tck, der=1)
    typical = np.median(d)
    reversed_ = np.sign(typical) * d < -REVERSAL_FRACTION * abs(typical)
    if typical == 0 or reversed_.any():
        where = fine[np.argmax(reversed_)] if reversed_.any() else float("nan")
        return (
            f"wave speed reverses sign at s ≈ {where:.2f} (dt/ds changes sign within "
            f"s ∈ [{window[0]:g}, {min(s_cut, window[1]):g}]); no wavelength"
        )
    return None


def _wavelength(run: _Run, s_cut: float, window: tuple[float, float], weighting: str, spline_rms: float) -> _Estimate:
    """:func:`wavelength` on plain arrays (``values`` = λ(s); ``extra``: zeros (dict of arrays over
    the zero-curvature points), tck (the spline t(s)), n_iso)."""
    try:
        kappa = run.field("kappa")
    except _Missing as err:
        return _Estimate.failed(str(err))
    last = run.last_period()
    if run.span(last) < PERIOD - 0.5 * run.dt:
        return _Estimate.failed("window shorter than 1 period")

    def fail(reason, zeros=None, tck=None, prof=None, n_iso=0):
        return _Estimate.failed(reason, prof, zeros=zeros, tck=tck, n_iso=n_iso)

    t_l, k_l = run.t[last], kappa[last]
    amp = np.max(np.abs(k_l), axis=0)
    if amp.max() <= ROUNDOFF_CURVATURE:
        return fail("no undulation: κ ≡ 0 in the last period")
    tz, j, direction = _zero_crossings(run, t_l, k_l, amp > ZERO_AMPLITUDE_FRACTION * amp.max())
    if tz is None:
        return fail("no zero-curvature points in the last period")
    n_p = len(tz)
    label = _isoline_labels(run, tz, j, direction)
    keep = label >= 0
    iso_ids, iso = np.unique(label[keep], return_inverse=True)
    n_iso = len(iso_ids)

    def zero_points(t_aligned=None, lab=None):
        data = {
            "t": tz,
            "s": run.s[j],
            "direction": direction,
            "isoline": lab if lab is not None else np.full(n_p, -1),
        }
        if t_aligned is not None:
            data["t_aligned"] = t_aligned
        return data

    if n_iso < MIN_ISOLINES:
        return fail(f"fewer than {MIN_ISOLINES} usable isolines ({n_iso})", zeros=zero_points(), n_iso=n_iso)
    jk, tk = j[keep], tz[keep]
    nodes, node = np.unique(jk, return_inverse=True)
    n_nodes = len(nodes)
    tau, offsets = _align(tk, node, iso, n_nodes, n_iso)
    t_aligned = np.full(n_p, np.nan)
    t_aligned[keep] = tk - offsets[iso]
    lab = np.full(n_p, -1)
    lab[keep] = iso
    zeros = zero_points(t_aligned, lab)
    # (iv) smoothing spline through the node means, weighted by the number of points per node
    counts = np.bincount(node, minlength=n_nodes).astype(float)
    s_nodes = run.s[nodes]
    if n_nodes < 4:
        return fail("isolines cover fewer than 4 nodes", zeros=zeros, n_iso=n_iso)
    tck = splrep(s_nodes, tau, w=np.sqrt(counts), k=3, s=counts.sum() * spline_rms**2)
    # (v) λ(s) at the nodes covered by the isolines
    covered = (run.s >= s_nodes[0] - S_TOL) & (run.s <= s_nodes[-1] + S_TOL)
    slope = np.full(len(run.s), np.nan)
    slope[covered] = splev(run.s[covered], tck, der=1)
    with np.errstate(divide="ignore"):
        lam = PERIOD / slope  # v = λ f with f = 1: λ = 1 / (dt/ds)
    reason = _reversal(tck, s_nodes, s_cut, window)
    if reason is not None:
        return fail(reason, zeros=zeros, tck=tck, prof=lam, n_iso=n_iso)
    anterior = (window[0], s_cut)
    sel = _window_mask(run.s, anterior)
    if not np.all(np.isfinite(lam[sel])) or not sel.any():
        return fail(
            f"isolines do not cover s ∈ [{anterior[0]:g}, {anterior[1]:g}]",
            zeros=zeros,
            tck=tck,
            prof=lam,
            n_iso=n_iso,
        )
    mean, std = body_stats(lam, run.s, anterior, weighting)
    return _Estimate(mean, std, lam, extra={"zeros": zeros, "tck": tck, "n_iso": n_iso})


#: Above this many zero-curvature points _spacing_below leaves the question to the tree query.
_BRUTE_FORCE_POINTS = 600


def _spacing_below(pts: np.ndarray, spacing: float) -> bool:
    """True when every point's nearest neighbour is certainly closer than ``spacing``.

    Then the 90th percentile of the nearest-neighbour distances (which cannot exceed their maximum)
    is too, and the linking distance is ISOLINE_EPS whatever its exact value: the usual case, and
    the tree query and percentile it skips cost more than the rest of the isoline search.  The
    margin covers the rounding by which these brute-force distances may differ from the tree's.
    """
    if len(pts) > _BRUTE_FORCE_POINTS:
        return False
    largest = 0.0
    # a zero point's nearest neighbour has its crossing direction (the third coordinate, 2 ×
    # DIRECTION_SEPARATION apart otherwise), so the search runs within each direction on (s, t)
    for direction in np.unique(pts[:, 2]):
        s, t = pts[pts[:, 2] == direction, :2].T
        if len(s) < 2:
            return False
        d2 = (s[:, None] - s[None, :]) ** 2 + (t[:, None] - t[None, :]) ** 2
        np.fill_diagonal(d2, np.inf)
        largest = max(largest, float(np.max(np.min(d2, axis=1))))
    return math.sqrt(largest) < spacing * (1 - 1e-9)


def _align(t: np.ndarray, node: np.ndarray, iso: np.ndarray, n_nodes: int, n_iso: int):
    """Least-squares fit of t_p = τ[node_p] + o[iso_p] with o[0] = 0 (isoline 0 is the reference).

    τ is eliminated from the normal equations (τ = node mean of t − o), leaving an n_iso − 1 square
    system for the offsets (its Schur complement), regular because every isoline shares nodes with
    the reference set (_overlapping_set).  Returns (τ per node, o per isoline).
    """
    C = np.zeros((n_nodes, n_iso))
    np.add.at(C, (node, iso), 1.0)  # points of isoline i at node j
    per_node = C.sum(axis=1)
    sum_node = np.bincount(node, weights=t, minlength=n_nodes)
    sum_iso = np.bincount(iso, weights=t, minlength=n_iso)
    schur = np.diag(C.sum(axis=0)) - C.T @ (C / per_node[:, None])
    rhs = sum_iso - C.T @ (sum_node / per_node)
    offsets = np.zeros(n_iso)
    if n_iso > 1:
        offsets[1:] = np.linalg.solve(schur[1:, 1:], rhs[1:])
    tau = (sum_node - C @ offsets) / per_node
    return tau, offsets


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Connected components of the undirected graph on nodes 0 … n−1 with edges u[k]–v[k]: int32 labels
    numbered in the order of each component's smallest node, as scipy's
    ``csgraph.connected_components(directed=False)`` numbers them (the isoline ranking breaks ties
    of size by that order).  Min-label hooking with pointer jumping on the edge arrays: the sparse
    matrix a csgraph call builds costs more than the search on these few hundred points."""
    root = np.arange(n)  # root[x] <= x, in the component of x
    while len(u):
        ru, rv = root[u], root[v]
        if np.array_equal(ru, rv):
            break
        low = np.minimum(ru, rv)
        np.minimum.at(root, ru, low)  # hook each root on the smallest root it is linked to
        np.minimum.at(root, rv, low)
        while True:  # every node straight to its root
            jumped = root[root]
            if np.array_equal(jumped, root):
                break
            root = jumped
    return np.unique(root, return_inverse=True)[1].astype(np.int32)


def _overlapping_set(label: np.ndarray, node: np.ndarray) -> np.ndarray:
    """Relabel isolines 0, 1, … (largest first) keeping only those that share nodes, directly or via
    others, with the largest; the rest become −1.  Offsets between isolines that never cover a common
    node could not be estimated."""
    ok = label >= 0
    if not ok.any():
        return label
    ids, inv, sizes = np.unique(label[ok], return_inverse=True, return_counts=True)
    order = np.argsort(-sizes, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    iso = rank[inv]  # 0 = largest
    n_iso = len(ids)
    node_ids, nd = np.unique(node[ok], return_inverse=True)
    # bipartite graph isolines ↔ nodes
    comp = _components(n_iso + len(node_ids), iso, n_iso + nd)
    out = np.full(len(label), -1)
    out[np.flatnonzero(ok)] = np.where(comp[iso] == comp[0], iso, -1)
    # renumber the surviving isolines consecutively (keeps 0 = largest)
    surv = np.unique(out[out >= 0])
    remap = np.full(n_iso, -1)
    remap[surv] = np.arange(len(surv))
    out[out >= 0] = remap[out[out >= 0]]
    return out
