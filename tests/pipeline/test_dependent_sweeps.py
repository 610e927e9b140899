"""Dependent sweeps (undulate.pipeline.products): points an analysis chose, resolved over a base sweep,
simulated through the point store and read back; the uncertainty's resimulated S8 bodies as the case."""

import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import fake_solver  # noqa: F401  (importing it registers the simulator FAKE)
from undulate.model.parameters import DIMENSIONLESS_KEYS, Parameters, make_parameters
from undulate.pipeline import jobs
from undulate.pipeline.aggregate import write_aggregate
from undulate.pipeline.catalogue import DEPENDENT_SWEEPS, DependentSweep, analysis_product, entry_hash
from undulate.pipeline.products import dependent_sweep_config, run_dependent_sweep
from undulate.pipeline.sweeps import SweepError, expand_sweep

REPO = Path(__file__).resolve().parents[2]
NUMERICS = {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}
FAKE = "fake_solver:simulate_batch"
S8_SPEC = {
    "preset": "c_elegans",
    "fixed": {"N": 24, "retry": False},
    "axes": [
        {"name": "E", "values": [1.0e4, 1.0e5, 1.0e6]},
        {"name": "xi", "values": [1.0e-3, 1.0e-2]},
        {"name": "mu", "values": [1.0e-3, 1.0]},
    ],
    "derived": [{"rule": "fang_yen_gait"}],
}
RESIM = DependentSweep("R", "resimulated bodies", source="points", base="S8", exact=True, fields="none")


def _config():
    return {"numerics": dict(NUMERICS), "chunk_size": 4, "sweeps": {"S8": S8_SPEC}}


def _points(n=5, seed=0):
    """Overrides with all 17 digits (what an analysis computes), as a DependentSweep source."""
    rng = np.random.default_rng(seed)
    values = {
        "E": 10 ** rng.uniform(4, 6, n),
        "xi": 10 ** rng.uniform(-3, -1, n),
        "mu": 10 ** rng.uniform(-3, 1, n),
        "f": rng.uniform(0.5, 2.0, n),
        "lam0": rng.uniform(1.0, 1.6, n),
        "A0": rng.uniform(2.5, 8.0, n),
    }
    ds = xr.Dataset({k: ("point", v) for k, v in values.items()}, coords={"point": np.arange(n)})
    ds["label"] = ("point", np.array([f"p{i}" for i in range(n)]))
    return ds


def _old_style(s8: xr.Dataset, overrides) -> Parameters:
    """The parameters the uncertainty product built itself before its runs went through the store: every
    constant of the S8 aggregate (numerics, masks, body constants) and the point's physical overrides."""
    names = {f for f in Parameters.__dataclass_fields__} - {"physical", "lam0", "A0", *DIMENSIONLESS_KEYS}
    base = {k: (v.item() if hasattr(v, "item") else v) for k, v in s8.attrs.items() if k in names}
    base.update({k: float(s8.attrs[f"phys_{k}"]) for k in ("L0", "R", "poisson")})
    return make_parameters(**base, **overrides)


@pytest.fixture(scope="module")
def s8_aggregate(tmp_path_factory):
    results = tmp_path_factory.mktemp("s8")
    sweep = expand_sweep(_config(), "S8")
    jobs.run_points(list(sweep.points), results, sweep.fields, simulator=FAKE)
    return write_aggregate(sweep, results, results / "S8.nc", _config())


def test_exact_points_resolve_as_the_base_sweep_and_are_simulated_unrounded(s8_aggregate):
    source = _points()
    sweep = expand_sweep(dependent_sweep_config(RESIM, source, _config()), "R")
    assert len(sweep.points) == 5
    for i, point in enumerate(sweep.points):
        overrides = {k: float(source[k].values[i]) for k in ("E", "xi", "mu", "f", "lam0", "A0")}
        assert point.params.to_dict() == _old_style(s8_aggregate, overrides).to_dict()
        assert point.params.N == 24 and point.params.retry is False  # S8's fixed, over the config's numerics
        assert point.params.physical.f == overrides["f"] and point.params.lam0 == overrides["lam0"]
    # the same points rounded (a dependent sweep without exact) are other parameters
    rounded = expand_sweep(
        dependent_sweep_config(DependentSweep("R", "r", "points", base="S8"), source, _config()), "R"
    )
    assert any(a.params.lam0 != b.params.lam0 for a, b in zip(rounded.points, sweep.points))
    # without a base the points take the dependent sweep's own preset and fixed only
    bare = expand_sweep(
        dependent_sweep_config(DependentSweep("R", "r", "points", preset="c_elegans"), source, _config()), "R"
    )
    assert bare.points[0].params.N == NUMERICS["N"]
    # the storage precision of its fields is the entry's own (float32 unless it says otherwise), and a wrong
    # one is refused naming the dependent sweep's key
    assert bare.fields.dtype == "float32"
    precise = DependentSweep("R", "r", "points", preset="c_elegans", fields="all", fields_dtype="float64")
    assert expand_sweep(dependent_sweep_config(precise, source, _config()), "R").fields.dtype == "float64"
    wrong = DependentSweep("R", "r", "points", preset="c_elegans", fields="all", fields_dtype="float16")
    with pytest.raises(SweepError, match=r"sweeps\.R\.fields_dtype"):
        expand_sweep(dependent_sweep_config(wrong, source, _config()), "R")


def test_a_base_sweep_with_sub_grids_or_missing_is_refused():
    config = _config()
    with pytest.raises(KeyError, match="not in the config"):
        dependent_sweep_config(DependentSweep("R", "r", "points", base="S9"), _points(), config)
    config["sweeps"]["G"] = {"grids": [{"name": "one", "axes": [{"name": "a", "values": [1.0]}]}]}
    with pytest.raises(ValueError, match="sub-grids"):
        dependent_sweep_config(DependentSweep("R", "r", "points", base="G"), _points(), config)


def test_a_rebuild_simulates_nothing_and_says_so(tmp_path, monkeypatch):
    log = tmp_path / "calls.log"
    monkeypatch.setenv("FAKE_SOLVER_LOG", str(log))
    source = tmp_path / "points.nc"
    _points(4).to_netcdf(source)
    first = run_dependent_sweep(RESIM, source, tmp_path, tmp_path / "R.nc", _config(), simulator=FAKE)
    assert (first.attrs["n_simulated"], first.attrs["n_reused"]) == (4, 0)
    assert len(log.read_text().splitlines()) == 4
    again = run_dependent_sweep(RESIM, source, tmp_path, tmp_path / "R.nc", _config(), simulator=FAKE)
    assert (again.attrs["n_simulated"], again.attrs["n_reused"]) == (0, 4)
    assert len(log.read_text().splitlines()) == 4  # nothing simulated the second time
    assert list(again["label"].values) == ["p0", "p1", "p2", "p3"]
    np.testing.assert_array_equal(again["phys_mu"].values, _points(4)["mu"].values)  # stored unrounded
    assert "kappa" not in again  # scalars only


def test_a_source_without_points_simulates_nothing(tmp_path, monkeypatch):
    log = tmp_path / "calls.log"
    monkeypatch.setenv("FAKE_SOLVER_LOG", str(log))
    source = tmp_path / "points.nc"
    _points(0).to_netcdf(source)
    out = run_dependent_sweep(RESIM, source, tmp_path, tmp_path / "R.nc", _config(), simulator=FAKE)
    assert out.sizes["point"] == 0 and out.attrs["n_points"] == 0 and out.attrs["n_simulated"] == 0
    assert not log.exists()
    with xr.open_dataset(tmp_path / "R.nc") as ds:
        assert ds.sizes["point"] == 0


def test_the_uncertainty_reads_the_resimulated_sweep_as_the_pipeline_writes_it(tmp_path):
    """The registry's S8_resim: resolved over the config's S8, simulated (fake solver: D_I = D_F, so D_I/D = 1/2
    everywhere) and aggregated by the pipeline, then read by the uncertainty product."""
    from analysis.test_uncertainty import PRODUCT_OPTIONS
    from figures import test_chapter6 as t6
    from undulate.analysis import uncertainty as unc
    from undulate.analysis.experiments import DATA_DIR
    from undulate.analysis.products import chapter6 as ch6

    dep = next(d for d in DEPENDENT_SWEEPS if d.id == "S8_resim")
    assert dep.base == "S8" and dep.exact and dep.source == "uncertainty_resim_points"
    points_entry = analysis_product(dep.source)
    assert points_entry.options_id == "uncertainty" and "gait" not in points_entry.inputs  # no kinematics
    assert analysis_product("uncertainty").inputs["S8_resim"].name == dep.id
    fits = ch6.fits({"data": DATA_DIR / "fang_yen_2010.csv"}, {})
    s8 = t6._s8()
    inputs = {"fits": fits, "S8": s8, "inference": ch6.inference({"S8": s8, "fits": fits}, {})}
    options = {**PRODUCT_OPTIONS, "resimulate": 2}
    points = unc.resimulation_points(inputs, options)
    points.to_netcdf(tmp_path / "points.nc")
    resim = run_dependent_sweep(
        dep, tmp_path / "points.nc", tmp_path, tmp_path / "S8_resim.nc", _config(), simulator=FAKE
    )
    assert resim.attrs["n_simulated"] == points.sizes["point"] == 3 * 121 + 1
    with xr.open_dataset(tmp_path / "S8_resim.nc") as ds:
        resim = ds.load()
    products = {
        **inputs,
        "water": ch6.water({"S6": t6._water_map(), "S6_diag": t6._water_line()}, {}),
        "gait": ch6.gait_transition(dict(zip(("S9", "S9_kin"), t6._s9())) | {"fits": fits}, {}),
        "drag_fit": ch6.drag_fit(
            {"S10": t6._s10(), "sznitman": DATA_DIR / "sznitman_2010.csv", "gagnon": DATA_DIR / "gagnon.csv"}, {}
        ),
        "S8_resim": resim,
    }
    out = unc.uncertainty(products, options)
    np.testing.assert_array_equal(out["resim_share"].values, 0.5)
    assert out.attrs["resim_runs"] == 3 * 121 and out.attrs["resim_failed"] == 0
    assert out.attrs["resim_simulated"] == 3 * 121 + 1 and out.attrs["resim_reused"] == 0
    assert math.isfinite(float(out["resim_check_difference"]))


def _hash_before_the_new_fields(entry) -> str:
    """entry_hash as it was computed before Analysis.options_from and DependentSweep.base/exact/fields_dtype existed."""
    import hashlib
    import json
    from dataclasses import asdict

    fields = {
        k: v
        for k, v in asdict(entry).items()
        if k not in ("resources", "caption", "options_from", "base", "exact", "fields_dtype")
    }
    payload = json.dumps({"type": type(entry).__name__, **fields}, sort_keys=True, default=repr, separators=(",", ":"))
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def test_the_new_entry_fields_leave_the_other_entries_hashes_alone():
    """options_from, base, exact and fields_dtype enter an entry's hash only when set, so adding them reran
    nothing else (S8_resim sets base and exact, S2_regime_points fields_dtype: those two reran)."""
    import dataclasses

    from undulate.pipeline.catalogue import ANALYSES

    unset = [d for d in DEPENDENT_SWEEPS if d.id != "S8_resim" and d.fields_dtype is None]
    assert len(unset) == len(DEPENDENT_SWEEPS) - 2
    for entry in unset + [a for a in ANALYSES if not a.options_from]:
        assert entry_hash(entry) == _hash_before_the_new_fields(entry), entry.id
    dep = next(d for d in DEPENDENT_SWEEPS if d.id != "S8_resim")
    assert entry_hash(dep) != entry_hash(dataclasses.replace(dep, base="S8"))
    assert entry_hash(dep) != entry_hash(dataclasses.replace(dep, exact=True))
    assert entry_hash(dep) != entry_hash(
        dataclasses.replace(dep, fields_dtype="float32" if dep.fields_dtype else "float64")
    )
    product = analysis_product("uncertainty")
    assert product.options_id == "uncertainty"
    assert entry_hash(product) != entry_hash(dataclasses.replace(product, options_from="other"))


def test_the_points_analysis_takes_the_options_of_the_uncertainty():
    from undulate.pipeline.config import load_config
    from undulate.pipeline.options import ConfigError

    with pytest.raises(ConfigError, match=r"uncertainty_resim_points\.seed.*reads the options of analysis.uncertainty"):
        load_config([REPO / "config" / "smoke.yaml"], {"analysis": {"uncertainty_resim_points": {"seed": 1}}})


def test_nothing_the_resimulated_points_rest_on_follows_the_kinematics():
    """An edit of the wave-kinematics code reruns gait_transition and so uncertainty, but neither the points'
    analysis nor S8_resim: no kinematics input upstream of them, no analysis/waves module in their fingerprints."""
    from undulate.pipeline.catalogue import ANALYSES
    from undulate.pipeline.provenance import code_sources

    dep = next(d for d in DEPENDENT_SWEEPS if d.id == "S8_resim")
    by_id = {a.id: a for a in ANALYSES}
    seen, todo = set(), [dep.source]
    while todo:
        entry = by_id[todo.pop()]
        seen.add(entry.id)
        for item in entry.inputs.values():
            assert item.kind != "kinematics", (entry.id, item)
            if item.kind == "analysis" and item.name not in seen:
                todo.append(item.name)
            if item.kind == "sweep":
                assert item.name not in {d.id for d in DEPENDENT_SWEEPS}, (entry.id, item)
    assert seen == {"uncertainty_resim_points", "fang_yen_fits", "material_inference"}
    for target in (by_id[dep.source].compute, "undulate.pipeline.products:run_dependent_sweep"):
        assert not [label for label, _ in code_sources(target) if label.startswith("analysis/waves")], target
    from undulate.pipeline.kinematics import KINEMATICS_TARGET

    assert any(label.startswith("analysis/waves/amplitude.py") for label, _ in code_sources(KINEMATICS_TARGET))
    # while the product itself does read the kinematics (through gait_transition)
    assert by_id["gait_transition"].inputs["S9_kin"].kind == "kinematics"
    assert by_id["uncertainty"].inputs["gait"].name == "gait_transition"
