"""Fixtures for the figure tests: synthetic sweep aggregates and the analysis products made from them."""

import pytest

from figures.synthetic_data import synthetic_convergence, write_convergence_inputs, write_showcase_inputs


@pytest.fixture(autouse=True)
def _close_figures():
    """Draw functions hand their figure back open; close them so tests do not pile up canvases."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture
def showcase_paths(tmp_path):
    return write_showcase_inputs(tmp_path)


@pytest.fixture
def convergence_paths(tmp_path):
    return write_convergence_inputs(tmp_path, synthetic_convergence(n_failed=3))
