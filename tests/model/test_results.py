"""model.results: lazily built fields give the same arrays and compute only what is read."""

import numpy as np

from undulate.model.parameters import make_parameters
from undulate.model.results import LazyFields
from undulate.model.solver import simulate


def test_lazy_fields_compute_each_field_once_and_only_when_read():
    calls = []

    def maker(name, value):
        def make():
            calls.append(name)
            return np.full(3, value)

        return make

    fields = LazyFields({"a": maker("a", 1.0), "b": maker("b", 2.0)})
    assert list(fields) == ["a", "b"] and len(fields) == 2 and "a" in fields
    assert calls == []  # listing the names computes nothing
    np.testing.assert_array_equal(fields["b"], 2.0)
    np.testing.assert_array_equal(fields["b"], 2.0)
    assert calls == ["b"]
    import pickle

    copy = pickle.loads(pickle.dumps(fields))  # a result sent to another process carries every field
    assert isinstance(copy, dict) and sorted(copy) == ["a", "b"] and sorted(calls) == ["a", "b"]


def test_the_fields_of_a_run_are_the_state_history_on_the_nodes():
    result = simulate(make_parameters("showcase", T=1.0))
    f = result.fields
    assert set(f) == {"r2", "r3", "theta", "kappa", "kappa0", "sigma2", "sigma3", "u2", "u3", "omega"}
    n_t, n_s = len(result.t), len(result.s)
    assert all(f[name].shape == (n_t, n_s) for name in f)
    assert np.all(f["kappa"][:, [0, -1]] == 0.0)  # free ends carry no bending (Eq. 3.22's boundary)
    assert np.max(np.abs(f["kappa"][:, 1:-1])) > 1.0  # the swimmer bends
    # the lazily built preferred curvature is the wave of the parameters
    from undulate.model.actuation import preferred_curvature

    np.testing.assert_array_equal(f["kappa0"], preferred_curvature(result.params, result.s, result.t))
    # node velocities are the time derivative of the node positions (centred differences, interior times)
    dt = np.diff(result.t)[0]
    np.testing.assert_allclose(
        (f["r3"][2:] - f["r3"][:-2]) / (2 * dt), f["u3"][1:-1], atol=0.05 * np.max(np.abs(f["u3"]))
    )
