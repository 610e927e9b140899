"""The banded LU with partial pivoting of the Newton step and its solve, compiled (the algorithm of LAPACK's
dgbtf2/dgbtrs, the forward elimination done during the factorisation).

The Jacobian of the interleaved unknowns (:mod:`undulate.model.rod`) has KL = KU = 4 diagonals below and
above; it is stored as LAPACK stores a band matrix for a pivoted LU, entry (i, j) at ``ab[j, KV + i − j]``
with ``KV = KL + KU`` and KL extra rows on top for the fill-in of row interchanges.  Compiled rather than
LAPACK called from Python: docs/CHOICES.md, "Compiled time step".
"""

from __future__ import annotations

from numba import njit

from .compile_flags import FASTMATH, NO_ALLOCATION

__all__ = ["KL", "KU", "KV", "BAND_ROWS", "factor_and_solve"]

#: Lower and upper bandwidth of the Jacobian in the interleaved ordering (x, y, θ per node).
KL = 4
KU = 4
#: Row of the main diagonal in LU band storage (KL rows of fill-in above the KU super-diagonals).
KV = KL + KU
BAND_ROWS = 2 * KL + KU + 1


@njit(cache=True, fastmath=FASTMATH, **NO_ALLOCATION)
def factor_and_solve(ab, pivots, inv_pivots, x):
    """Factorise the band matrix in ``ab`` in place (P A = L U) and solve A y = x, ``y`` into ``x``;
    returns False if A is singular.  ``pivots``, ``inv_pivots``: work arrays of length n, left holding
    the row interchanges and 1/U_jj.

    The forward elimination L z = P x is done column by column with the multipliers the
    factorisation has just computed, as dgbtrs would do it after (the same operations in the same
    order), so the right-hand side is updated while they are at hand; the back substitution then
    multiplies by the reciprocal pivots the factorisation computed anyway instead of dividing by the
    pivots (dgbtrs divides).  The solution differs from LAPACK's by rounding times the condition
    number: 2.4e-16 relative on a well-conditioned random band matrix, 1e-11 to 2e-11 on the showcase's stiff
    Jacobian (``benchmarks/solver_profile.py`` prints it), with the same backward error (tests/model).  Row
    interchanges are rare here (one or two per factorisation, near the free ends), so a column
    without one and without pending fill-in takes a loop of fixed length KL × KU.
    """
    n = ab.shape[0]
    column = _FIRST_COLUMN
    for j in range(n):
        column = _eliminate(ab, pivots, inv_pivots, x, j, column)
        if column[0]:
            return False
    for j in range(n - 1, -1, -1):
        _substitute(ab, inv_pivots, x, j)
    return True


#: What one column of the factorisation hands the next (:func:`_eliminate`): singular so far, whether
#: p0 … p4 hold the next column's entries on and below the diagonal, those entries, and the last
#: column touched by the row interchanges so far.
_FIRST_COLUMN = (False, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0)


@njit(cache=True, inline="always", fastmath=FASTMATH, **NO_ALLOCATION)
def _eliminate(ab, pivots, inv_pivots, x, j, column):
    """Column ``j`` of the factorisation and of the forward elimination; ``column`` is what column
    j − 1 handed on (:data:`_FIRST_COLUMN`), and the same is returned for column j + 1.

    The fast path keeps the next column's entries on and below the diagonal in registers (p0 … p4):
    its pivot search and division then wait for the arithmetic that updated them, not for their
    store and reload (LU + solve 9.0 -> 6.7-6.9 us on the showcase's Jacobian, benchmarks/solver_profile.py;
    docs/CHOICES.md, "Compiled time step")."""
    _, carried, p0, p1, p2, p3, p4, last_col = column
    n = ab.shape[0]
    km = min(KL, n - 1 - j)
    if km == KL and last_col <= j + KU:
        if not carried:
            p0, p1, p2, p3, p4 = ab[j, KV], ab[j, KV + 1], ab[j, KV + 2], ab[j, KV + 3], ab[j, KV + 4]
        a0 = abs(p0)
        # no row interchange: no entry below the diagonal larger than it (the search below keeps the
        # first of equal ones, so this is the same test)
        if not (abs(p1) > a0 or abs(p2) > a0 or abs(p3) > a0 or abs(p4) > a0):
            pivots[j] = j
            if p0 == 0.0:
                return True, False, p0, p1, p2, p3, p4, last_col
            inv = 1.0 / p0
            inv_pivots[j] = inv
            l1 = p1 * inv
            l2 = p2 * inv
            l3 = p3 * inv
            l4 = p4 * inv
            ab[j, KV + 1] = l1
            ab[j, KV + 2] = l2
            ab[j, KV + 3] = l3
            ab[j, KV + 4] = l4
            xj = x[j]
            x[j + 1] -= l1 * xj
            x[j + 2] -= l2 * xj
            x[j + 3] -= l3 * xj
            x[j + 4] -= l4 * xj
            # column j + 1: its diagonal and the three entries below become the next p0 … p3
            col = j + 1
            u = ab[col, KV - 1]
            p0 = ab[col, KV] - l1 * u
            p1 = ab[col, KV + 1] - l2 * u
            p2 = ab[col, KV + 2] - l3 * u
            p3 = ab[col, KV + 3] - l4 * u
            ab[col, KV] = p0
            ab[col, KV + 1] = p1
            ab[col, KV + 2] = p2
            ab[col, KV + 3] = p3
            p4 = ab[col, KV + 4]  # row j + 5: below the rows this column eliminates
            for c in range(2, KU + 1):
                col = j + c
                base = KV - c
                u = ab[col, base]
                ab[col, base + 1] -= l1 * u
                ab[col, base + 2] -= l2 * u
                ab[col, base + 3] -= l3 * u
                ab[col, base + 4] -= l4 * u
            return False, True, p0, p1, p2, p3, p4, j + KU
    # a row interchange, fill-in pending or the last columns: LAPACK's general column (the registers
    # hold what the memory holds)
    jp = 0
    best = abs(ab[j, KV])
    for i in range(1, km + 1):
        if abs(ab[j, KV + i]) > best:
            best = abs(ab[j, KV + i])
            jp = i
    pivots[j] = j + jp
    if ab[j, KV + jp] == 0.0:
        return True, False, p0, p1, p2, p3, p4, last_col
    last_col = max(last_col, min(j + KU + jp, n - 1))
    if jp != 0:
        swapped = x[j + jp]
        x[j + jp] = x[j]
        x[j] = swapped
        for col in range(j, last_col + 1):
            a = ab[col, KV + jp + j - col]
            ab[col, KV + jp + j - col] = ab[col, KV + j - col]
            ab[col, KV + j - col] = a
    inv = 1.0 / ab[j, KV]
    inv_pivots[j] = inv
    if km > 0:
        for i in range(1, km + 1):
            ab[j, KV + i] *= inv
        xj = x[j]
        for i in range(1, km + 1):
            x[j + i] -= ab[j, KV + i] * xj
        for col in range(j + 1, last_col + 1):
            u = ab[col, KV + j - col]
            if u != 0.0:
                for i in range(1, km + 1):
                    ab[col, KV + j + i - col] -= ab[j, KV + i] * u
    return False, False, p0, p1, p2, p3, p4, last_col


@njit(cache=True, inline="always", fastmath=FASTMATH, **NO_ALLOCATION)
def _substitute(ab, inv_pivots, x, j):
    """Column ``j`` of the back substitution U y = z (columns from the last to the first): row j of U
    holds KV entries right of the diagonal, stored in column j's first KV slots (ab[j, KV + i − j] for
    the rows i = j − KV … j − 1, those above the first row left out)."""
    xj = x[j] * inv_pivots[j]
    x[j] = xj
    if j >= KV:
        for i in range(KV):
            x[j - KV + i] -= ab[j, i] * xj
    else:
        for i in range(j):
            x[i] -= ab[j, KV + i - j] * xj
