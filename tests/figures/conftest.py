"""Fixtures for the figure tests: synthetic sweep aggregates and the analysis products made from them."""

import pytest

from figures.synthetic_data import synthetic_convergence, write_convergence_inputs, write_showcase_inputs


@pytest.fixture(autouse=True)
def _close_figures():
    """Draw functions hand their figure back open; close them so tests do not pile up canvases."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="module")
def showcase_paths(tmp_path_factory):
    """Written once per module: the tests only read them (renders write into their own tmp_path)."""
    return write_showcase_inputs(tmp_path_factory.mktemp("showcase"))


@pytest.fixture(scope="module")
def convergence_paths(tmp_path_factory):
    return write_convergence_inputs(tmp_path_factory.mktemp("convergence"), synthetic_convergence(n_failed=3))
