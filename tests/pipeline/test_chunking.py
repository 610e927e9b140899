"""Hash-bucket chunking (undulate.pipeline.chunking): which job simulates a point."""

import random

import pytest

from undulate.pipeline.chunking import MIN_CHUNK_DIGITS, chunk_buckets, default_n_chunks


def _ids(n, seed=0):
    rng = random.Random(seed)
    return [f"{rng.getrandbits(64):016x}" for _ in range(n)]


def test_every_point_lands_in_the_bucket_of_its_id():
    ids = _ids(200)
    buckets = chunk_buckets(ids, 8)
    assert sorted(pid for members in buckets.values() for pid in members) == sorted(ids)
    for name, members in buckets.items():
        n, _, b = name.partition("-")
        assert int(n) == 8 and all(int(pid, 16) % 8 == int(b) for pid in members)


def test_bucket_names_sort_as_numbers_and_empty_buckets_are_no_jobs():
    assert MIN_CHUNK_DIGITS == 3
    ids = ["0" * 15 + "1", "0" * 15 + "3", "0" * 14 + "11"]  # buckets 1, 3 and 17 % 16 = 1
    assert chunk_buckets(ids, 16) == {"16-001": [ids[0], ids[2]], "16-003": [ids[1]]}
    names = list(chunk_buckets(_ids(5000), 2048))
    assert names == sorted(names) and all(len(n.partition("-")[2]) == 4 for n in names)  # 2047 has 4 digits
    assert list(chunk_buckets(["f" * 16], 1)) == ["1-000"]
    assert chunk_buckets([], 4) == {}


def test_doubling_the_chunks_splits_each_bucket_in_two():
    ids = _ids(300, seed=1)
    coarse, fine = chunk_buckets(ids, 4), chunk_buckets(ids, 8)
    for name, members in coarse.items():
        b = int(name.partition("-")[2])
        children = [f"8-{c:03d}" for c in (b, b + 4)]
        assert sorted(members) == sorted(pid for c in children for pid in fine.get(c, []))


def test_extending_a_grid_leaves_old_points_in_their_buckets():
    old = _ids(100, seed=2)
    new = old + _ids(50, seed=3)
    n = default_n_chunks(len(new), 16)
    assert n == default_n_chunks(len(old), 16) * 2 or n == default_n_chunks(len(old), 16)
    before, after = chunk_buckets(old, n), chunk_buckets(new, n)
    for name, members in before.items():
        assert set(members) <= set(after[name])


@pytest.mark.parametrize(
    "n_points, size, expected",
    [
        (0, 10, 1),
        (1, 10, 1),
        (10, 10, 1),
        (11, 10, 2),
        (20, 10, 2),
        (21, 10, 4),
        (40, 10, 4),
        (41, 10, 8),
        (100, 10, 16),
        (1891, 256, 8),
        (23905, 1, 32768),
    ],
)
def test_default_number_of_chunks_is_the_power_of_two_above_points_per_chunk(n_points, size, expected):
    assert default_n_chunks(n_points, size) == expected
