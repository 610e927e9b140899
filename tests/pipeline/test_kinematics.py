"""The kinematics job's core request: two processes only where a sweep is large enough to gain from them."""

from __future__ import annotations

from undulate.pipeline.kinematics import PARALLEL_FROM_POINTS, job_threads


def test_a_small_sweep_asks_for_one_core_and_a_large_one_for_its_workers():
    assert job_threads(1) == 1
    assert job_threads(PARALLEL_FROM_POINTS - 1) == 1
    assert job_threads(PARALLEL_FROM_POINTS) == 2
    assert job_threads(1891, workers=3) == 3  # S2 at the thesis resolution
