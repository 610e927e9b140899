"""The banded LU with partial pivoting of the Newton step and its solve, compiled (the algorithm of LAPACK's
dgbtf2/dgbtrs, the forward elimination done during the factorisation).

The Jacobian of the interleaved unknowns (:mod:`undulate.model.rod`) has KL = KU = 4 diagonals below and
above; it is stored as LAPACK stores a band matrix for a pivoted LU, entry (i, j) at ``ab[j, KV + i − j]``
with ``KV = KL + KU`` and KL extra rows on top for the fill-in of row interchanges.  Compiled rather than
LAPACK called from Python: docs/CHOICES.md, "Compiled time step".
"""

from __future__ import annotations

from numba import njit

from .compile_flags import FASTMATH

__all__ = ["KL", "KU", "KV", "BAND_ROWS", "factor_and_solve"]

#: Lower and upper bandwidth of the Jacobian in the interleaved ordering (x, y, θ per node).
KL = 4
KU = 4
#: Row of the main diagonal in LU band storage (KL rows of fill-in above the KU super-diagonals).
KV = KL + KU
BAND_ROWS = 2 * KL + KU + 1
# the register windows below are written out for these bandwidths
if (KL, KU) != (4, 4):
    raise ImportError("banded: the register windows assume KL = KU = 4")


@njit(cache=True, fastmath=FASTMATH)
def factor_and_solve(ab, pivots, inv_pivots, x):
    """Factorise the band matrix in ``ab`` in place (P A = L U) and solve A y = x, ``y`` into ``x``;
    returns False if A is singular.  ``pivots``, ``inv_pivots``: work arrays of length n, left holding
    the row interchanges and 1/U_jj.

    The forward elimination L z = P x is done column by column with the multipliers the
    factorisation has just computed, as dgbtrs would do it after (the same operations in the same
    order), so the right-hand side is updated while they are at hand; the back substitution then
    multiplies by the reciprocal pivots the factorisation computed anyway instead of dividing by the
    pivots (dgbtrs divides).  The solution differs from LAPACK's by rounding times the condition
    number: 2.4e-16 relative on a well-conditioned random band matrix, 2.2e-11 on the showcase's stiff
    Jacobian (``benchmarks/solver_profile.py``), with the same backward error (tests/model).

    Row interchanges are rare here (one or two per factorisation, near the free ends).  A column
    without one and without pending fill-in is eliminated in registers (:func:`_eliminate_in_registers`):
    the 5 × 5 window the elimination of column j reads and writes is carried from column to column in
    local variables, so the chain from one pivot to the next does not pass through memory; the
    window is written back to ``ab`` before a column that needs the general path.
    """
    n = ab.shape[0]
    last_col = 0  # last column touched by the row interchanges so far
    j = 0
    while j < n:
        if last_col <= j + KU and j + KU < n:
            done = _eliminate_in_registers(ab, pivots, inv_pivots, x, j)
            if done > j:
                last_col = max(last_col, done - 1 + KU)
                j = done
                continue
        # the general column: pivot search, row interchange, elimination in memory (dgbtf2)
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
        j += 1
    _back_substitute_in_registers(ab, inv_pivots, x)
    for j in range(min(KV, n) - 1, -1, -1):  # the first KV rows, whose columns of U are shorter
        xj = x[j] * inv_pivots[j]
        x[j] = xj
        for i in range(j):
            x[i] -= ab[j, KV + i - j] * xj
    return True


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _back_substitute_in_registers(ab, inv_pivots, x):
    """The back substitution U y = z (``y`` into ``x``) for the rows KV … n − 1, column by column
    from the last: y_j = z_j / U_jj, then column j of U times y_j is taken from the KV entries of z
    above.  Column j of U holds those KV entries in its first KV slots (ab[j, i] is row j − KV + i).

    The KV entries still to be completed (w0…w7, rows j − 8 … j − 1) and the next y (``top``) are
    carried from column to column in local variables; each entry of z gets the same updates in the
    same order as in a loop over memory, so the bits are the same."""
    n = ab.shape[0]
    if n <= KV:
        return
    top = x[n - 1]
    w0, w1, w2, w3 = x[n - 9], x[n - 8], x[n - 7], x[n - 6]
    w4, w5, w6, w7 = x[n - 5], x[n - 4], x[n - 3], x[n - 2]
    for j in range(n - 1, KV - 1, -1):
        xj = top * inv_pivots[j]
        x[j] = xj
        w0 -= ab[j, 0] * xj
        w1 -= ab[j, 1] * xj
        w2 -= ab[j, 2] * xj
        w3 -= ab[j, 3] * xj
        w4 -= ab[j, 4] * xj
        w5 -= ab[j, 5] * xj
        w6 -= ab[j, 6] * xj
        w7 -= ab[j, 7] * xj
        top, w7, w6, w5, w4, w3, w2, w1 = w7, w6, w5, w4, w3, w2, w1, w0
        w0 = x[j - KV - 1] if j > KV else 0.0
    # rows KV − 1 … 0 are back in x for the short columns: top is row KV − 1, w1…w7 rows 0 … KV − 2
    x[KV - 1] = top
    x[0], x[1], x[2], x[3], x[4], x[5], x[6] = w1, w2, w3, w4, w5, w6, w7


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _eliminate_in_registers(ab, pivots, inv_pivots, x, start):
    """Eliminate columns ``start``, ``start`` + 1, … while each needs no row interchange, has a
    non-zero pivot and its window lies inside the matrix (column j + KU exists); returns the first
    column not eliminated (``start`` if none was), whose window is then back in ``ab``.

    The window of column j: p0…p4 its entries in rows j…j+4 (p0 the pivot), u1…u4 the entries of
    row j in columns j+1…j+4, and mRC the entries of rows j+R, columns j+C (R, C = 1…4), which the
    elimination updates, mRC −= lR uC with lR = pR / p0: the operations of the general path in the
    same order, so the bits are the same.  Moving to column j + 1 shifts the window by one row and
    column and reads the entries entering it from ``ab``, which no elimination has touched yet."""
    n = ab.shape[0]
    j = start
    p0, p1, p2, p3, p4 = ab[j, KV], ab[j, KV + 1], ab[j, KV + 2], ab[j, KV + 3], ab[j, KV + 4]
    u1, u2, u3, u4 = ab[j + 1, KV - 1], ab[j + 2, KV - 2], ab[j + 3, KV - 3], ab[j + 4, KV - 4]
    m11, m21, m31, m41 = ab[j + 1, KV], ab[j + 1, KV + 1], ab[j + 1, KV + 2], ab[j + 1, KV + 3]
    m12, m22, m32, m42 = ab[j + 2, KV - 1], ab[j + 2, KV], ab[j + 2, KV + 1], ab[j + 2, KV + 2]
    m13, m23, m33, m43 = ab[j + 3, KV - 2], ab[j + 3, KV - 1], ab[j + 3, KV], ab[j + 3, KV + 1]
    m14, m24, m34, m44 = ab[j + 4, KV - 3], ab[j + 4, KV - 2], ab[j + 4, KV - 1], ab[j + 4, KV]
    while True:
        a0 = abs(p0)
        if abs(p1) > a0 or abs(p2) > a0 or abs(p3) > a0 or abs(p4) > a0 or p0 == 0.0:
            break  # a row interchange or a zero pivot: the general path takes this column
        pivots[j] = j
        inv = 1.0 / p0
        inv_pivots[j] = inv
        l1 = p1 * inv
        l2 = p2 * inv
        l3 = p3 * inv
        l4 = p4 * inv
        ab[j, KV] = p0
        ab[j, KV + 1] = l1
        ab[j, KV + 2] = l2
        ab[j, KV + 3] = l3
        ab[j, KV + 4] = l4
        xj = x[j]
        x[j + 1] -= l1 * xj
        x[j + 2] -= l2 * xj
        x[j + 3] -= l3 * xj
        x[j + 4] -= l4 * xj
        # row j is final: U's entries right of the diagonal
        ab[j + 1, KV - 1] = u1
        ab[j + 2, KV - 2] = u2
        ab[j + 3, KV - 3] = u3
        ab[j + 4, KV - 4] = u4
        m11 -= l1 * u1
        m21 -= l2 * u1
        m31 -= l3 * u1
        m41 -= l4 * u1
        m12 -= l1 * u2
        m22 -= l2 * u2
        m32 -= l3 * u2
        m42 -= l4 * u2
        m13 -= l1 * u3
        m23 -= l2 * u3
        m33 -= l3 * u3
        m43 -= l4 * u3
        m14 -= l1 * u4
        m24 -= l2 * u4
        m34 -= l3 * u4
        m44 -= l4 * u4
        if j + 1 + KU >= n:  # the next column's window would leave the matrix: the block back to ab
            _store_inner_block(
                ab, j, (m11, m21, m31, m41), (m12, m22, m32, m42), (m13, m23, m33, m43), (m14, m24, m34, m44)
            )
            return j + 1
        j += 1
        # shift the window: column j's entries in rows j…j+4, row j's in columns j+1…j+4, and the
        # new row j+4 and column j+4 of the inner block, read from ab (not yet touched)
        p0, p1, p2, p3, p4 = m11, m21, m31, m41, ab[j, KV + 4]
        u1, u2, u3, u4 = m12, m13, m14, ab[j + 4, KV - 4]
        m11, m21, m31, m41 = m22, m32, m42, ab[j + 1, KV + 3]
        m12, m22, m32, m42 = m23, m33, m43, ab[j + 2, KV + 2]
        m13, m23, m33, m43 = m24, m34, m44, ab[j + 3, KV + 1]
        m14, m24, m34, m44 = ab[j + 4, KV - 3], ab[j + 4, KV - 2], ab[j + 4, KV - 1], ab[j + 4, KV]
    # the window of column j back to ab, for the general path
    ab[j, KV], ab[j, KV + 1], ab[j, KV + 2], ab[j, KV + 3], ab[j, KV + 4] = p0, p1, p2, p3, p4
    ab[j + 1, KV - 1], ab[j + 2, KV - 2], ab[j + 3, KV - 3], ab[j + 4, KV - 4] = u1, u2, u3, u4
    _store_inner_block(ab, j, (m11, m21, m31, m41), (m12, m22, m32, m42), (m13, m23, m33, m43), (m14, m24, m34, m44))
    return j


@njit(cache=True, inline="always", fastmath=FASTMATH)
def _store_inner_block(ab, j, column1, column2, column3, column4):
    """The inner block of column j's window (rows j+1…j+4 of columns j+1…j+4, each column's four
    entries top to bottom) back into ``ab``."""
    ab[j + 1, KV], ab[j + 1, KV + 1], ab[j + 1, KV + 2], ab[j + 1, KV + 3] = column1
    ab[j + 2, KV - 1], ab[j + 2, KV], ab[j + 2, KV + 1], ab[j + 2, KV + 2] = column2
    ab[j + 3, KV - 2], ab[j + 3, KV - 1], ab[j + 3, KV], ab[j + 3, KV + 1] = column3
    ab[j + 4, KV - 3], ab[j + 4, KV - 2], ab[j + 4, KV - 1], ab[j + 4, KV] = column4
