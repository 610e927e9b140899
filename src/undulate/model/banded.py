"""The banded LU with partial pivoting of the Newton step, compiled (the algorithm of LAPACK's dgbtf2/dgbtrs).

The Jacobian of the interleaved unknowns (:mod:`undulate.model.rod`) has KL = KU = 4 diagonals below and
above; it is stored as LAPACK stores a band matrix for a pivoted LU, entry (i, j) at ``ab[j, KV + i − j]``
with ``KV = KL + KU`` and KL extra rows on top for the fill-in of row interchanges.  Compiled rather than
LAPACK called from Python: docs/CHOICES.md, "Compiled time step".
"""

from __future__ import annotations

from numba import njit

__all__ = ["KL", "KU", "KV", "BAND_ROWS", "band_lu", "band_solve"]

#: Lower and upper bandwidth of the Jacobian in the interleaved ordering (x, y, θ per node).
KL = 4
KU = 4
#: Row of the main diagonal in LU band storage (KL rows of fill-in above the KU super-diagonals).
KV = KL + KU
BAND_ROWS = 2 * KL + KU + 1


@njit(cache=True)
def band_lu(ab, pivots):
    """Factorise the band matrix in ``ab`` in place (P A = L U); returns False if it is singular.

    Row interchanges are rare here (one or two per factorisation, near the free ends), so a
    column without one and without pending fill-in takes a loop of fixed length KL × KU.
    """
    n = ab.shape[0]
    last_col = 0  # last column touched by the row interchanges so far
    for j in range(n):
        km = min(KL, n - 1 - j)
        jp = 0
        best = abs(ab[j, KV])
        for i in range(1, km + 1):
            if abs(ab[j, KV + i]) > best:
                best = abs(ab[j, KV + i])
                jp = i
        pivots[j] = j + jp
        if ab[j, KV + jp] == 0.0:
            return False
        last_col = max(last_col, min(j + KU + jp, n - 1))
        if jp == 0 and km == KL and last_col == j + KU:
            inv = 1.0 / ab[j, KV]
            l1 = ab[j, KV + 1] * inv
            l2 = ab[j, KV + 2] * inv
            l3 = ab[j, KV + 3] * inv
            l4 = ab[j, KV + 4] * inv
            ab[j, KV + 1] = l1
            ab[j, KV + 2] = l2
            ab[j, KV + 3] = l3
            ab[j, KV + 4] = l4
            for c in range(1, KU + 1):
                col = j + c
                base = KV - c
                u = ab[col, base]
                if u != 0.0:
                    ab[col, base + 1] -= l1 * u
                    ab[col, base + 2] -= l2 * u
                    ab[col, base + 3] -= l3 * u
                    ab[col, base + 4] -= l4 * u
            continue
        if jp != 0:
            for col in range(j, last_col + 1):
                a = ab[col, KV + jp + j - col]
                ab[col, KV + jp + j - col] = ab[col, KV + j - col]
                ab[col, KV + j - col] = a
        if km > 0:
            inv = 1.0 / ab[j, KV]
            for i in range(1, km + 1):
                ab[j, KV + i] *= inv
            for col in range(j + 1, last_col + 1):
                u = ab[col, KV + j - col]
                if u != 0.0:
                    for i in range(1, km + 1):
                        ab[col, KV + j + i - col] -= ab[j, KV + i] * u
    return True


@njit(cache=True)
def band_solve(ab, pivots, x):
    """Solve with the factors of :func:`band_lu`; ``x`` holds the right-hand side and the solution."""
    n = ab.shape[0]
    for j in range(n - 1):
        lm = min(KL, n - 1 - j)
        p = pivots[j]
        if p != j:
            tmp = x[p]
            x[p] = x[j]
            x[j] = tmp
        xj = x[j]
        if xj != 0.0:
            for i in range(1, lm + 1):
                x[j + i] -= ab[j, KV + i] * xj
    for j in range(n - 1, -1, -1):
        if x[j] != 0.0:
            x[j] /= ab[j, KV]
            xj = x[j]
            for i in range(max(0, j - KV), j):
                x[i] -= ab[j, KV + i - j] * xj
