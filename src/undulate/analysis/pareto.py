"""Beyond the thesis: speed–COT Pareto fronts of three gait-modulation strategies (§5.4's open question).

The thesis ends Chapter 5 asking whether frequency or waveform modulation gives the better
trade-off between speed and Cost of Transport, and calls the joint problem over (f, λ0, A0)
"multivariate optimization, beyond the scope of this thesis" (§5.4).  This module answers it
for the model, at the characteristic point of Fig 5.1 (grid S4) and at three viscosities of
the generic swimmer of Figs 5.5–5.8 (grid S5):

* **frequency** — only f changes, the waveform stays fixed (option ``fixed_waveform``: the
  observed λ0 = 1, c0 = 1, or the fastest waveform at the site);
* **waveform** — only (λ0, A0) change, at the site's frequency (the optimal waveforms of D17);
* **joint** — f, λ0 and A0 together.

A front is ``COT_front(s) = min {COT : U ≥ s}`` over the candidate gaits of a strategy, the
speed s in units of the site's top speed U_top (fastest waveform at the site's frequency,
option ``reference_speed``) and the COT relative to the COT of that fastest gait, with or without
a BMR (β = BMR·T/W of the fastest gait; the Fig 5.2E convention BMR = 0.1 W_max by default).
Physical speed and COT follow the bookkeeping of :func:`undulate.analysis.optima.normalised_cot`.

Candidates come from the grids (interpolated by the shape splines of
:mod:`undulate.analysis.optima`); at the viscosity sites, where the grids have one frequency
only, the frequency strategy is a short directly simulated line.  Then the joint optimum of
each target speed is refined with the simulator itself: ``scipy.optimize.differential_evolution``
on a penalised objective (COT + penalty·shortfall of U below the target) in a box around the
grid optimum, the grid optimum being a member of the initial population; every generation is
``simulate_scalars`` (only scalars kept).  The reported refined optimum is the best *feasible*
simulated candidate, so it is never worse than the simulated grid optimum when that one is
feasible; the interpolation error of the grid is reported separately.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline
from scipy.optimize import differential_evolution

from ..model.parameters import Parameters, make_parameters
from ..model.results import usable as status_usable
from ..model.solver import simulate_scalars
from . import optima
from .labels import var_attrs

__all__ = ["STRATEGIES", "CASES", "TARGETS", "Candidates", "cheapest_at", "front", "pareto", "Simulator"]

STRATEGIES = ("frequency", "waveform", "joint")
CASES = ("no BMR", "BMR")
#: target speeds U/U_top of the refinement and of the answer (the brief: 50, 70, 90 %)
TARGETS = (0.5, 0.7, 0.9)
#: the BMR as a fraction of W of the site's fastest gait (Fig 5.2E convention, docs/CHOICES.md E34)
BMR_FRACTION = 0.1
#: speed levels of the waveform fronts (the fastest waveform, level 1, is added)
FRONT_LEVELS = tuple(np.round(np.arange(0.05, 0.951, 0.05), 6))
#: the speed axis of the stored fronts, in units of U_top
SPEED_AXIS = np.round(np.arange(0.02, 2.001, 0.02), 6)
#: viscosities µ/µ0 of the S5 sites (nearest grid values are used)
VISCOSITY_SITES = (1.0, 1e2, 1e4)
#: the directly simulated frequency line at a viscosity site: f/f(µ) in this log10 range
LINE_DECADES = (-1.0, 1.0)
LINE_POINTS = 11
#: observed waveform of the frequency strategy (thesis §5.2.1: λ0 = 1, A0 = 2π)
OBSERVED_WAVEFORM = (1.0, 2 * math.pi)
#: refinement defaults: population, generations, half-widths of the box around the grid optimum
#: (decades of f, λ0, relative amplitude), penalty weight, feasibility tolerance on U
POPULATION, GENERATIONS = 8, 4
MIN_POPULATION = 5  # scipy's differential_evolution needs at least 5 members
BOX = (0.15, 0.15, 0.15)
PENALTY = 50.0
FEASIBLE_TOL = 1e-3
SEED = 20240209


def cheapest_at(c: "Candidates", target: float) -> tuple[float, np.ndarray]:
    """``min {COT : U ≥ target}`` over the candidates of a strategy and the gait that attains it.

    Candidates of one curve (``c.curve``, in their natural order, e.g. increasing frequency or
    speed level) are joined by straight segments, so a target between two samples is met by the
    interpolated gait rather than by the next faster sample.  (NaN, NaN) if nothing is that fast.
    """
    ok = np.isfinite(c.speed) & np.isfinite(c.cot)
    best, gait = math.inf, np.full(3, np.nan)
    nodes = np.flatnonzero(ok & (c.speed >= target))
    if nodes.size:
        k = nodes[np.argmin(c.cot[nodes])]
        best, gait = float(c.cot[k]), c.gait[k].copy()
    s0, s1 = c.speed[:-1], c.speed[1:]
    crossing = (
        ok[:-1]
        & ok[1:]
        & (c.curve[1:] == c.curve[:-1])
        & (np.minimum(s0, s1) <= target)
        & (target <= np.maximum(s0, s1))
        & (s0 != s1)
    )
    for k in np.flatnonzero(crossing):
        w = (target - s0[k]) / (s1[k] - s0[k])
        value = float(c.cot[k] + w * (c.cot[k + 1] - c.cot[k]))
        if value < best:
            best = value
            log_f = (1 - w) * math.log10(c.gait[k, 0]) + w * math.log10(c.gait[k + 1, 0])
            gait = np.array([10**log_f, *((1 - w) * c.gait[k, 1:] + w * c.gait[k + 1, 1:])])
    return (best, gait) if math.isfinite(best) else (math.nan, gait)


def front(c: "Candidates", axis) -> np.ndarray:
    """The Pareto front ``min {COT : U ≥ s}`` of a strategy for every required speed s of ``axis``."""
    return np.array([cheapest_at(c, float(s))[0] for s in np.atleast_1d(axis)])


# ---------------------------------------------------------------------------- the simulator


class Simulator:
    """Batched, cached simulations of gaits (f_rel, λ0, amplitude) at one site.

    ``base`` holds every other parameter (numerics included) of the site's grid; (a, b) scale
    with the frequency along the site's diagonal, (a, b) = (a_s, b_s)·f_rel.
    """

    def __init__(self, base: Parameters, a_site: float, b_site: float, amplitude: str):
        self.base, self.a, self.b, self.amplitude = base, a_site, b_site, amplitude
        self.cache: dict[tuple, tuple[float, float]] = {}
        self.n_simulations = 0
        self.cpu_time = 0.0

    def _key(self, gait) -> tuple:
        return tuple(float(f"{v:.10g}") for v in gait)

    def params(self, gait) -> Parameters:
        f_rel, lam0, amp = gait
        return dataclasses.replace(
            self.base,
            a=self.a * f_rel,
            b=self.b * f_rel,
            lam0=lam0,
            A0=amp if self.amplitude == "A0" else 2 * math.pi * amp / lam0,
        )

    def run(self, gaits: Sequence[Sequence[float]]) -> np.ndarray:
        """(U*, W*) of every gait, simulating only those not cached (one batched call); NaN if failed."""
        keys = [self._key(g) for g in gaits]
        todo = list(dict.fromkeys(k for k in keys if k not in self.cache))
        if todo:
            tic = time.process_time()
            results = simulate_scalars([self.params(k) for k in todo])
            self.cpu_time += time.process_time() - tic
            self.n_simulations += len(todo)
            for k, sc in zip(todo, results):
                ok = status_usable(sc["status"])
                self.cache[k] = (float(sc["U"]), float(sc["W"])) if ok else (math.nan, math.nan)
        return np.array([self.cache[k] for k in keys])


def _base_parameters(sweep: xr.Dataset) -> Parameters:
    """The constant parameters of a sweep aggregate (its global attributes) as a Parameters set."""
    fields = {f.name for f in dataclasses.fields(Parameters)} - {"physical", "a", "b", "lam0", "A0"}
    values = {k: v.item() if hasattr(v, "item") else v for k, v in sweep.attrs.items() if k in fields}
    return make_parameters(**values)


# ---------------------------------------------------------------------------- candidates of a site


@dataclasses.dataclass
class Candidates:
    """Gaits (f_rel, λ0, amplitude) with their speed U/U_top and COT/COT_top; ``curve`` labels the
    samples of one continuous family (one frequency's speed levels, one waveform's frequency line)."""

    gait: np.ndarray  # (n, 3)
    speed: np.ndarray  # (n,)
    cot: np.ndarray  # (n,)
    curve: np.ndarray  # (n,) int

    @staticmethod
    def join(parts: Sequence["Candidates"]) -> "Candidates":
        parts = [p for p in parts if len(p.speed)]
        if not parts:
            return Candidates(np.zeros((0, 3)), np.zeros(0), np.zeros(0), np.zeros(0, int))
        curves, offset = [], 0
        for p in parts:  # keep the curves apart
            curves.append(p.curve + offset)
            offset += int(p.curve.max()) + 1
        return Candidates(
            np.concatenate([p.gait for p in parts]),
            np.concatenate([p.speed for p in parts]),
            np.concatenate([p.cot for p in parts]),
            np.concatenate(curves),
        )


@dataclasses.dataclass
class Site:
    name: str
    label: str
    mu_rel: float
    a: float
    b: float
    amplitude: str  # "A0" or "c0": the shape axis of the grid
    bounds: tuple  # ((log f lo, hi), (λ0 lo, hi), (amp lo, hi))
    U_top: float
    W_top: float
    candidates: dict  # strategy -> case -> Candidates
    simulator: Simulator


def _relative(U, W, f_rel, beta, site_U, site_W):
    """(U/U_top, COT/COT_top) with the BMR β of the top gait (optima.normalised_cot)."""
    speed = np.asarray(f_rel) * np.asarray(U) / site_U
    return speed, np.asarray(optima.normalised_cot(U, W, f_rel=f_rel, beta=beta, U_ref=site_U, W_ref=site_W))


def _level_candidates(opt: xr.Dataset, x: str, y: str, f_rel: float, beta: float, U_top: float, W_top: float):
    """The optimal waveforms of every speed level plus the fastest one of one shape slice."""
    lam = np.concatenate([opt[f"opt_{x}"].values, [float(opt[f"fastest_{x}"])]])
    amp = np.concatenate([opt[f"opt_{y}"].values, [float(opt[f"fastest_{y}"])]])
    U = np.concatenate([opt["opt_U"].values, [float(opt["fastest_U"])]])
    W = np.concatenate([opt["opt_W"].values, [float(opt["fastest_W"])]])
    speed, cot = _relative(U, W, f_rel, beta, U_top, W_top)
    gait = np.stack([np.full(len(lam), f_rel), lam, amp], axis=1)
    return Candidates(gait, speed, cot, np.zeros(len(lam), int))


def _fixed_waveform(opt_site: xr.Dataset, choice: str, x: str, y: str) -> tuple[float, float]:
    if choice == "fastest":
        return float(opt_site[f"fastest_{x}"]), float(opt_site[f"fastest_{y}"])
    if choice != "observed":
        raise ValueError(f"fixed_waveform must be 'observed' or 'fastest', got {choice!r}")
    lam0, A0 = OBSERVED_WAVEFORM
    return lam0, (A0 if y == "A0" else A0 * lam0 / (2 * math.pi))


def _characteristic_site(S4: xr.Dataset, x_c: float, options: Mapping, betas: Mapping[str, float]) -> Site:
    """Site 1: the characteristic point of Fig 5.1 on the S4 diagonal (all three strategies from the grid)."""
    ds = optima.mask_failed(S4[["U", "W", "status"]]).drop_vars("status")
    x_dim = [d for d in ds["U"].dims if d not in ("lam0", "A0", "c0")][0]
    y = "A0" if "A0" in ds.dims else "c0"
    cap = options.get("amplitude_cap", 12.0)
    levels = options.get("front_levels", FRONT_LEVELS)
    opt = optima.shape_optima(
        ds, "lam0", y, levels=levels, bmr=0.0, amplitude_cap=cap, refine=int(options.get("refine", optima.REFINE))
    )
    xs = ds[x_dim].values
    i_site = int(np.argmin(np.abs(np.log10(xs / x_c))))
    x_site = float(xs[i_site])
    site_opt = opt.isel({x_dim: i_site})
    U_top, W_top = float(site_opt["fastest_U"]), float(site_opt["fastest_W"])
    f_rel = xs / x_site
    a_site = float(np.ravel(S4["a"].isel({x_dim: i_site}).values)[0]) if "a" in S4.coords else x_site
    b_site = float(np.ravel(S4["b"].isel({x_dim: i_site}).values)[0]) if "b" in S4.coords else x_site * 10**-2.5

    lam_fixed, amp_fixed = _fixed_waveform(site_opt, options.get("fixed_waveform", "observed"), "lam0", y)
    fixed_U, fixed_W = [], []
    for i in range(len(xs)):
        surface = optima.ShapeSurface(
            ds["lam0"].values, ds[y].values, {v: ds[v].isel({x_dim: i}).transpose("lam0", y).values for v in ("U", "W")}
        )
        fixed_U.append(float(surface("U", lam_fixed, amp_fixed)))
        fixed_W.append(float(surface("W", lam_fixed, amp_fixed)))
    # the fixed waveform's line, densified by cubic splines in log f (positive U*, W* in log space)
    log_f = np.log10(f_rel)
    dense = np.linspace(log_f.min(), log_f.max(), 300)
    spline_U = CubicSpline(log_f, np.log(np.clip(fixed_U, 1e-300, None)))
    spline_W = CubicSpline(log_f, np.log(np.clip(fixed_W, 1e-300, None)))
    line_U, line_W, line_f = np.exp(spline_U(dense)), np.exp(spline_W(dense)), 10**dense

    candidates: dict[str, dict[str, Candidates]] = {s: {} for s in STRATEGIES}
    for case, beta in betas.items():
        speed, cot = _relative(line_U, line_W, line_f, beta, U_top, W_top)
        candidates["frequency"][case] = Candidates(
            np.stack([line_f, np.full_like(line_f, lam_fixed), np.full_like(line_f, amp_fixed)], axis=1),
            speed,
            cot,
            np.zeros(len(line_f), int),
        )
        candidates["waveform"][case] = _level_candidates(site_opt, "lam0", y, 1.0, beta, U_top, W_top)
        candidates["joint"][case] = Candidates.join(
            [
                _level_candidates(opt.isel({x_dim: i}), "lam0", y, float(f_rel[i]), beta, U_top, W_top)
                for i in range(len(xs))
            ]
            + [candidates["frequency"][case]]
        )
    amp_hi = min(float(ds[y].max()), float(cap)) if (cap is not None and y == "A0") else float(ds[y].max())
    bounds = (
        (float(log_f.min()), float(log_f.max())),
        (float(ds["lam0"].min()), float(ds["lam0"].max())),
        (float(ds[y].min()), amp_hi),
    )
    simulator = Simulator(_base_parameters(S4), a_site, b_site, y)
    return Site(
        "characteristic",
        f"(a, b) = ({a_site:.3g}, {b_site:.3g}), f = f_c",
        1.0,
        a_site,
        b_site,
        y,
        bounds,
        U_top,
        W_top,
        candidates,
        simulator,
    )


def _viscosity_sites(S5: xr.Dataset, options: Mapping, betas: Mapping[str, float]) -> list[Site]:
    """Sites 2–4: viscosities of S5 (waveform strategy from the grid, frequency line simulated)."""
    ds = optima.mask_failed(S5[["U", "W", "status"]]).drop_vars("status")
    y = "c0" if "c0" in ds.dims else "A0"
    levels = options.get("front_levels", FRONT_LEVELS)
    mus = ds["mu_rel"].values
    wanted = options.get("viscosities", VISCOSITY_SITES)
    picks = sorted({int(np.argmin(np.abs(np.log10(mus / m)))) for m in wanted})
    lo, hi = options.get("line_decades", LINE_DECADES)
    line_f = np.logspace(lo, hi, int(options.get("line_points", LINE_POINTS)))
    base = _base_parameters(S5)
    sites = []
    for i in picks:
        sub = ds.isel(mu_rel=i)
        opt = optima.shape_optima(
            sub, "lam0", y, levels=levels, bmr=0.0, refine=int(options.get("refine", optima.REFINE))
        )
        U_top, W_top = float(opt["fastest_U"]), float(opt["fastest_W"])
        a = float(np.ravel(S5["a"].isel(mu_rel=i).values)[0])
        b = float(np.ravel(S5["b"].isel(mu_rel=i).values)[0])
        simulator = Simulator(base, a, b, y)
        lam_fixed, amp_fixed = _fixed_waveform(opt, options.get("fixed_waveform", "observed"), "lam0", y)
        gaits = np.stack([line_f, np.full_like(line_f, lam_fixed), np.full_like(line_f, amp_fixed)], axis=1)
        line = simulator.run(gaits)
        candidates: dict[str, dict[str, Candidates]] = {s: {} for s in STRATEGIES}
        for case, beta in betas.items():
            speed, cot = _relative(line[:, 0], line[:, 1], line_f, beta, U_top, W_top)
            candidates["frequency"][case] = Candidates(gaits, speed, cot, np.zeros(len(line_f), int))
            candidates["waveform"][case] = _level_candidates(opt, "lam0", y, 1.0, beta, U_top, W_top)
            # no grid spans f and the waveform here: the joint grid front is the better of the two
            candidates["joint"][case] = Candidates.join([candidates["frequency"][case], candidates["waveform"][case]])
        bounds = (
            (lo, hi),
            (float(ds["lam0"].min()), float(ds["lam0"].max())),
            (float(ds[y].min()), float(ds[y].max())),
        )
        mu = float(mus[i])
        sites.append(Site(f"mu_rel={mu:g}", f"µ/µ0 = {mu:g}", mu, a, b, y, bounds, U_top, W_top, candidates, simulator))
    return sites


# ---------------------------------------------------------------------------- refinement


def _refine(site: Site, case: str, beta: float, target: float, seed_gait: np.ndarray, options: Mapping) -> dict:
    """Joint (f, λ0, amplitude) optimum of COT subject to U ≥ target·U_top, by the simulator itself."""
    box = options.get("box", BOX)
    population = max(MIN_POPULATION, int(options.get("population", POPULATION)))
    generations = int(options.get("generations", GENERATIONS))
    penalty = float(options.get("penalty", PENALTY))
    centre = np.array([math.log10(seed_gait[0]), seed_gait[1], seed_gait[2]])
    half = np.array([box[0], box[1], box[2] * seed_gait[2]])
    limits = [(max(lo, c - h), min(hi, c + h)) for (lo, hi), c, h in zip(site.bounds, centre, half)]
    centre = np.clip(centre, [lo for lo, _ in limits], [hi for _, hi in limits])
    rng = np.random.default_rng(SEED)
    span = np.array([hi - lo for lo, hi in limits])
    init = np.vstack([centre, np.array([lo for lo, _ in limits]) + rng.random((population - 1, 3)) * span])
    evaluated: list[tuple[np.ndarray, float, float]] = []

    def measure(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        gaits = np.column_stack([10 ** z[:, 0], z[:, 1], z[:, 2]])
        UW = site.simulator.run(gaits)
        speed, cot = _relative(UW[:, 0], UW[:, 1], gaits[:, 0], beta, site.U_top, site.W_top)
        for g, s, c in zip(gaits, speed, cot):
            evaluated.append((g, float(s), float(c)))
        return speed, cot

    def objective(z):  # vectorised: z has shape (3, S)
        speed, cot = measure(np.atleast_2d(z.T))
        shortfall = np.clip((target - speed) / target, 0.0, None)
        value = cot * (1.0 + penalty * shortfall**2) + penalty * shortfall
        return np.where(np.isfinite(value), value, 1e12)

    differential_evolution(
        objective,
        limits,
        init=init,
        maxiter=generations,
        polish=False,
        vectorized=True,
        updating="deferred",
        seed=SEED,
        tol=0.0,
    )
    gaits = np.array([g for g, _, _ in evaluated])
    speed = np.array([s for _, s, _ in evaluated])
    cot = np.array([c for _, _, c in evaluated])
    feasible = speed >= target * (1 - FEASIBLE_TOL)
    best = int(np.flatnonzero(feasible)[np.argmin(cot[feasible])]) if feasible.any() else -1
    grid_sim = evaluated[0]  # the grid optimum (first member of the initial population)
    return {
        "gait": gaits[best] if best >= 0 else np.full(3, np.nan),
        "speed": speed[best] if best >= 0 else math.nan,
        "cot": cot[best] if best >= 0 else math.nan,
        "grid_speed": grid_sim[1],
        "grid_cot": grid_sim[2],
        "grid_feasible": bool(grid_sim[1] >= target * (1 - FEASIBLE_TOL)),
        "n_evaluations": len(evaluated),
    }


# ---------------------------------------------------------------------------- the analysis product


#: the joint optima stored per (site, case, target): grid (interpolated, then simulated) and refined
_JOINT = (
    "grid_COT",
    "grid_U",
    "grid_f_rel",
    "grid_lam0",
    "grid_amp",
    "grid_COT_simulated",
    "grid_U_simulated",
    "refined_COT",
    "refined_U",
    "refined_f_rel",
    "refined_lam0",
    "refined_amp",
    "n_evaluations",
)


def _joint_meta(amp_names) -> dict[str, str]:
    """long_name of each of :data:`_JOINT` (the amplitude axis named after the site grids)."""
    return {
        "grid_COT": "joint grid optimum: COT/COT_top (interpolated)",
        "grid_U": "joint grid optimum: U/U_top (interpolated; = the target)",
        "grid_f_rel": "joint grid optimum: f/f_site",
        "grid_lam0": "joint grid optimum: lambda0",
        "grid_amp": f"joint grid optimum: amplitude ({'/'.join(sorted(amp_names))} of the site grid)",
        "grid_COT_simulated": "joint grid optimum simulated: COT/COT_top",
        "grid_U_simulated": "joint grid optimum simulated: U/U_top",
        "refined_COT": "refined joint optimum (simulated): COT/COT_top",
        "refined_U": "refined joint optimum: U/U_top",
        "refined_f_rel": "refined joint optimum: f/f_site",
        "refined_lam0": "refined joint optimum: lambda0",
        "refined_amp": "refined joint optimum: amplitude",
        "n_evaluations": "simulations of the refinement",
    }


def _joint_optima(sites, targets, refine_cases, betas, options) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The joint optimum of every site, case and target on the grid, and refined by simulation where asked."""
    shape = (len(sites), len(CASES), len(targets))
    store = {name: np.full(shape, np.nan) for name in _JOINT}
    grid_feasible = np.zeros(shape, bool)
    for i, site in enumerate(sites):
        for j, case in enumerate(CASES):
            joint = site.candidates["joint"][case]
            for t, target in enumerate(targets):
                cot, gait = cheapest_at(joint, float(target))
                if not math.isfinite(cot):
                    continue
                store["grid_COT"][i, j, t], store["grid_U"][i, j, t] = cot, target
                store["grid_f_rel"][i, j, t], store["grid_lam0"][i, j, t], store["grid_amp"][i, j, t] = gait
                if case not in refine_cases:
                    continue
                res = _refine(site, case, betas[case], float(target), gait, options)
                store["grid_COT_simulated"][i, j, t], store["grid_U_simulated"][i, j, t] = (
                    res["grid_cot"],
                    res["grid_speed"],
                )
                grid_feasible[i, j, t] = res["grid_feasible"]
                store["refined_COT"][i, j, t], store["refined_U"][i, j, t] = res["cot"], res["speed"]
                (store["refined_f_rel"][i, j, t], store["refined_lam0"][i, j, t], store["refined_amp"][i, j, t]) = res[
                    "gait"
                ]
                store["n_evaluations"][i, j, t] = res["n_evaluations"]
    return store, grid_feasible


def _strategy_fronts(sites, targets) -> tuple[np.ndarray, np.ndarray]:
    """Each strategy's Pareto front over :data:`SPEED_AXIS` and its COT at the targets, per site and case."""
    strategy_cot = np.full((len(sites), len(CASES), len(STRATEGIES), len(targets)), np.nan)
    fronts = np.full((len(sites), len(CASES), len(STRATEGIES), len(SPEED_AXIS)), np.nan)
    for i, site in enumerate(sites):
        for j, case in enumerate(CASES):
            for k, strategy in enumerate(STRATEGIES):
                c = site.candidates[strategy][case]
                fronts[i, j, k] = front(c, SPEED_AXIS)
                strategy_cot[i, j, k] = front(c, targets)
    return fronts, strategy_cot


def _add_comparisons(out: xr.Dataset) -> None:
    """The interpolation error at the grid optimum, the gain of refining it, and the joint optimum's saving."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out["interpolation_error_COT"] = (out["grid_COT_simulated"] / out["grid_COT"] - 1).assign_attrs(
            var_attrs("relative error of the interpolated COT at the grid optimum")
        )
        out["interpolation_error_U"] = (out["grid_U_simulated"] - out["grid_U"]).assign_attrs(
            var_attrs("error of the interpolated U/U_top at the grid optimum")
        )
        out["refinement_gain"] = (1 - out["refined_COT"] / out["grid_COT_simulated"]).assign_attrs(
            var_attrs("COT saving of the refined over the simulated grid optimum")
        )
        out["d_log_f"] = (np.log10(out["refined_f_rel"]) - np.log10(out["grid_f_rel"])).assign_attrs(
            var_attrs("refined minus grid optimum: log10 f", "decades")
        )
        out["d_lam0"] = (out["refined_lam0"] - out["grid_lam0"]).assign_attrs(var_attrs("refined minus grid: lambda0"))
        out["d_amp_rel"] = (out["refined_amp"] / out["grid_amp"] - 1).assign_attrs(
            var_attrs("refined over grid amplitude minus 1")
        )
        best_joint = out["refined_COT"].fillna(out["grid_COT"])
        for strategy in ("frequency", "waveform"):
            out[f"gain_{strategy}"] = (1 - best_joint / out["strategy_COT"].sel(strategy=strategy)).assign_attrs(
                var_attrs(f"COT saving of the joint optimum over the {strategy} strategy")
            )


def _add_sites(out: xr.Dataset, sites) -> None:
    out["site_label"] = ("site", [s.label for s in sites], var_attrs("site"))
    out["site_mu_rel"] = ("site", [s.mu_rel for s in sites], var_attrs("viscosity mu/mu0 of the site"))
    out["site_a"] = ("site", [s.a for s in sites], var_attrs("a at the site frequency"))
    out["site_b"] = ("site", [s.b for s in sites], var_attrs("b at the site frequency"))
    out["site_amplitude"] = ("site", [s.amplitude for s in sites], var_attrs("amplitude axis of the site grid"))


def pareto(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Fronts of the three strategies at the characteristic point and at S5 viscosities, refined joint optima.

    Inputs: ``S4``, ``S5`` (sweep aggregates) and ``frequency_modulation`` (its ``x_c`` locates f_c on
    the S4 diagonal).  Options (defaults): ``bmr_fraction`` (0.1), ``fixed_waveform`` (``observed``
    | ``fastest``), ``amplitude_cap`` (12), ``targets`` (0.5, 0.7, 0.9), ``viscosities`` (1, 1e2, 1e4),
    ``line_points`` (11), ``population`` (8), ``generations`` (4), ``box`` ((0.15, 0.15, 0.15)),
    ``simulate`` (true: refine the joint optima by simulation), ``refine_cases`` (both), ``front_levels``,
    ``refine`` (points per axis of the refined spline grid, 100).
    """
    tic = time.process_time()
    fraction = float(options.get("bmr_fraction", BMR_FRACTION))
    betas = {"no BMR": 0.0, "BMR": fraction}
    targets = np.asarray(options.get("targets", TARGETS), float)
    x_c = float(inputs["frequency_modulation"].attrs.get("x_c", 1.0)) if "frequency_modulation" in inputs else 1.0
    sites = [_characteristic_site(inputs["S4"], x_c, options, betas)]
    if "S5" in inputs:
        sites += _viscosity_sites(inputs["S5"], options, betas)
    refine_cases = list(options.get("refine_cases", CASES)) if options.get("simulate", True) else []
    fronts, strategy_cot = _strategy_fronts(sites, targets)
    store, grid_feasible = _joint_optima(sites, targets, refine_cases, betas, options)

    dims = ("site", "case", "target")
    out = xr.Dataset(
        coords={
            "site": ("site", [s.name for s in sites], var_attrs("site")),
            "case": ("case", list(CASES), var_attrs("cost without or with the BMR")),
            "strategy": ("strategy", list(STRATEGIES), var_attrs("modulated gait parameters")),
            "speed": ("speed", SPEED_AXIS, var_attrs("required speed U/U_top")),
            "target": ("target", targets, var_attrs("target speed U/U_top of the refinement")),
        }
    )
    out["front_COT"] = (
        ("site", "case", "strategy", "speed"),
        fronts,
        var_attrs("Pareto front: min COT/COT_top over gaits with U >= speed"),
    )
    out["strategy_COT"] = (
        ("site", "case", "strategy", "target"),
        strategy_cot,
        var_attrs("front COT/COT_top of each strategy at the targets (grids)"),
    )
    meta = _joint_meta({s.amplitude for s in sites})
    for name, values in store.items():
        out[name] = (dims, values, var_attrs(meta[name]))
    out["grid_feasible"] = (dims, grid_feasible, var_attrs("simulated grid optimum reaches the target speed"))
    _add_comparisons(out)
    _add_sites(out, sites)
    base = sites[0].simulator.base
    out.attrs.update(
        bmr_fraction=fraction,
        fixed_waveform=str(options.get("fixed_waveform", "observed")),
        x_c=x_c,
        n_simulations=int(sum(s.simulator.n_simulations for s in sites)),
        simulation_cpu_s=round(sum(s.simulator.cpu_time for s in sites), 2),
        cpu_time_s=round(time.process_time() - tic, 2),
        refined_cases=" | ".join(refine_cases),
        numerics=f"N={base.N}, dt={base.dt:g}, k={base.k}, iterate={int(base.iterate)}",
        reference="U_top, COT_top: the fastest waveform at the site's frequency (BMR = "
        f"{fraction:g} W_top in case 'BMR')",
    )
    return out
