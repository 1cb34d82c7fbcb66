"""Banded storage, a factor-once banded Cholesky and compiled banded solves / mat-vecs.

Storage used by the compiled kernels (n = size, kd = half bandwidth):

- ``rows[i, kd + j - i] = A[i, j]`` for ``|i - j| <= kd`` (full band by rows); the mat-vecs read
  M and C rows from a table of the distinct rows (:func:`history_rows`),
- the factor of :class:`BandedCholesky` (LAPACK ``dpbtrf`` through scipy, then scaled to a unit
  triangle and a diagonal so each substitution has one multiply-add per row on its critical path).

The compiled solves and mat-vecs use ``fastmath`` (the compiler may reorder their sums) and are
``forceinline``: LLVM inlines them into the compiled loops that call them, so their arithmetic is
part of each loop's own machine code, the same in the process that compiled it and in every
process that loads it from the cache. Called through a symbol instead, a loop ran either its own
re-optimised copy of a kernel or another definition of it loaded earlier in the process (there
when the process had compiled the kernels or called them directly), and the two could round
differently: a process that had compiled the kernels and a sweep worker loading them from the
cache differed in the last bits. A compiled function that calls these (``metrovib.engine.kernel._column`` and its
callers) is ``forceinline`` too; functions left behind a symbol have no ``fastmath`` arithmetic,
so every copy of them gives the same bits (``tests/test_engine_determinism.py``).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numba import njit

__all__ = ["half_bandwidth", "band_rows", "lapack_band", "BandedCholesky", "band_solve", "band_solve_multi",
           "band_matvec2", "history_rows", "newmark_solve_multi"]


def half_bandwidth(*mats) -> int:
    """Largest ``|i - j|`` over the nonzeros of the given sparse matrices."""
    kd = 0
    for m in mats:
        c = sp.coo_matrix(m)
        if c.nnz:
            kd = max(kd, int(np.max(np.abs(c.row - c.col))))
    return kd


def band_rows(A, kd: int) -> np.ndarray:
    """Full band of ``A`` stored by rows, shape (n, 2 kd + 1)."""
    c = sp.coo_matrix(A)
    out = np.zeros((A.shape[0], 2 * kd + 1))
    np.add.at(out, (c.row, kd + c.col - c.row), c.data)
    return out


def lapack_band(A, kd: int, upper: bool = False) -> np.ndarray:
    """LAPACK band storage ``ab[kd + i - j, j] = A[i, j]`` of a sparse matrix ``A``.

    The general-band layout (shape (2 kd + 1, n), for ``scipy.linalg.solve_banded``) or, with
    ``upper``, the upper triangle only (shape (kd + 1, n), for ``cholesky_banded``). Entries are
    read from the triangle they are stored in (an assembled "symmetric" matrix may differ from its
    transpose in the last bit), so the factor is the one of ``A`` exactly as assembled.
    """
    n = A.shape[0]
    if upper:
        c = sp.triu(sp.coo_matrix(A)).tocoo()
        ab = np.zeros((kd + 1, n))
        ab[kd + c.row - c.col, c.col] = c.data
        return ab
    c = sp.coo_matrix(A)
    ab = np.zeros((2 * kd + 1, n))
    np.add.at(ab, (kd + c.row - c.col, c.col), c.data)
    return ab


def history_rows(M, C, kd: int):
    """The band rows of M and C side by side, compressed to their distinct rows.

    Returns ``(table, index)`` with ``table[index[i]] = [M row i | C row i]`` (each ``2 kd + 1``
    wide, stored as by :func:`band_rows`). On a uniform mesh only a few dozen rows are distinct (the
    element matrices repeat node after node), so the mat-vec reads its coefficients from a table
    that stays in cache instead of streaming ``2 n (2 kd + 1)`` numbers every step; the values are
    the same, so the result is identical.
    """
    both = np.hstack([band_rows(M, kd), band_rows(C, kd)])
    table, index = np.unique(both, axis=0, return_inverse=True)
    return np.ascontiguousarray(table), np.ascontiguousarray(index.ravel().astype(np.int64))


class BandedCholesky:
    """``A = U^T U`` of a symmetric positive definite band matrix, kept as ``L D L^T`` arrays.

    With ``U = D^(1/2) W`` (``W`` unit upper triangular) the kernels store ``rows[j, k] = W[j, j+k]``
    (k = 1..kd), ``cols[i, k] = W[i-kd+k, i]`` (k = 0..kd-1) and ``d2 = 1 / U_jj^2``, so both
    substitutions are column-oriented: one multiply-add per row on the critical path.
    """

    def __init__(self, A, kd: int):
        n = A.shape[0]
        ab = lapack_band(A, kd, upper=True)
        try:
            u = sla.cholesky_banded(ab, lower=False)    # u[kd + i - j, j] = U[i, j]
        except np.linalg.LinAlgError as exc:
            raise np.linalg.LinAlgError(f"effective matrix is not positive definite ({exc})") from None
        self.n, self.kd = n, kd
        diag = u[kd].copy()
        rows = np.zeros((n, kd + 1))
        cols = np.zeros((n, kd + 1))
        for k in range(1, kd + 1):                      # U[j, j + k] = u[kd - k, j + k]
            rows[: n - k, k] = u[kd - k, k:] / diag[: n - k]
        for k in range(kd):                             # U[i - kd + k, i] = u[k, i]
            r = np.arange(n) - kd + k
            ok = r >= 0
            cols[ok, k] = u[k, ok] / diag[r[ok]]
        self.rows, self.cols, self.d2 = rows, cols, 1.0 / diag**2

    @property
    def arrays(self):
        """``(rows, cols, d2)`` for :func:`band_solve` / :func:`band_solve_multi`."""
        return self.rows, self.cols, self.d2

    def solve(self, b):
        """``A^{-1} b`` for a vector ``b`` with the compiled substitution."""
        xp = np.zeros(self.n + 2 * self.kd)
        xp[self.kd:self.kd + self.n] = b
        band_solve(self.rows, self.cols, self.d2, xp)
        return xp[self.kd:self.kd + self.n].copy()


@njit(cache=True, fastmath=True, forceinline=True)
def band_solve(rows, cols, d2, xp):
    """In place ``x <- A^{-1} x`` for ``A = W^T D W`` stored as in :class:`BandedCholesky`.

    ``xp`` is the vector padded with ``kd`` zeros on both sides (length n + 2 kd), so the inner
    loops have a fixed length; the padding may be overwritten and is left dirty.
    """
    n, w = rows.shape
    kd = w - 1
    for j in range(n):                                  # W^T z = b
        xj = xp[kd + j]
        row = rows[j]
        for k in range(1, kd + 1):
            xp[kd + j + k] -= row[k] * xj
    for j in range(n):
        xp[kd + j] *= d2[j]
    for i in range(n - 1, -1, -1):                      # W x = D^-1 z
        xi = xp[kd + i]
        col = cols[i]
        for k in range(kd):
            xp[i + k] -= col[k] * xi


@njit(cache=True, fastmath=True, forceinline=True)
def band_solve_multi(rows, cols, d2, xp):
    """In place solve for many right-hand sides, ``xp[n + 2 kd, r]`` padded like :func:`band_solve`."""
    n, w = rows.shape
    kd = w - 1
    r = xp.shape[1]
    for j in range(n):
        for k in range(1, kd + 1):
            c = rows[j, k]
            for m in range(r):
                xp[kd + j + k, m] -= c * xp[kd + j, m]
    for j in range(n):
        for m in range(r):
            xp[kd + j, m] *= d2[j]
    for i in range(n - 1, -1, -1):
        for k in range(kd):
            c = cols[i, k]
            for m in range(r):
                xp[i + k, m] -= c * xp[kd + i, m]


@njit(cache=True, fastmath=True, forceinline=True)
def band_matvec2(table, index, pp, qp, out, off):
    """``out[off + i] = (M p + C q)[i]`` with rows from :func:`history_rows`; ``pp``, ``qp`` are
    padded with kd zeros on both sides."""
    n = index.size
    w = table.shape[1] // 2
    for i in range(n):
        t = table[index[i]]
        s = 0.0
        for k in range(w):
            s += t[k] * pp[i + k] + t[w + k] * qp[i + k]
        out[off + i] = s


@njit(cache=True, fastmath=True, forceinline=True)
def newmark_solve_multi(table, index, rows, cols, d2, co, u, v, a, xp):
    """Fused Newmark predictor, history mat-vec and banded solve for many right-hand sides.

    ``xp[kd:kd+n] = K_hat^{-1} (M (a0 u + a2 v + a3 a) + C (a1 u + a4 v + a5 a))`` for states
    ``[n, R]`` in one forward and one backward sweep (row-oriented substitution, vectorised over
    the R realisations), so every row is touched while it is in cache; the predictor vectors live
    in a ring buffer of 2 kd + 1 rows. ``xp`` is a padded ``[n + 2 kd, R]`` array whose padding must
    stay zero.
    """
    n, R = u.shape
    w = table.shape[1] // 2
    kd = (w - 1) // 2
    acc = np.empty(R)               # local, so the compiler knows it aliases nothing
    pv = np.zeros((w, R))           # ring: state row i lives at (i + kd) % w
    qv = np.zeros((w, R))
    for i in range(min(kd, n)):
        for r in range(R):
            pv[i + kd, r] = co[0] * u[i, r] + co[2] * v[i, r] + co[3] * a[i, r]
            qv[i + kd, r] = co[1] * u[i, r] + co[4] * v[i, r] + co[5] * a[i, r]
    for j in range(n):
        i = j + kd                  # the row entering the window
        slot = (i + kd) % w
        if i < n:
            for r in range(R):
                pv[slot, r] = co[0] * u[i, r] + co[2] * v[i, r] + co[3] * a[i, r]
                qv[slot, r] = co[1] * u[i, r] + co[4] * v[i, r] + co[5] * a[i, r]
        else:
            for r in range(R):
                pv[slot, r] = 0.0
                qv[slot, r] = 0.0
        for r in range(R):
            acc[r] = 0.0
        s = j % w                   # slot of state row j - kd (k = 0); no division in the k loop
        t = table[index[j]]
        for k in range(w):          # state row j - kd + k
            mk = t[k]
            ck = t[w + k]
            for r in range(R):
                acc[r] += mk * pv[s, r] + ck * qv[s, r]
            s += 1
            if s == w:
                s = 0
        for k in range(kd):                             # W^T y = b, row j
            ck = cols[j, k]
            for r in range(R):
                acc[r] -= ck * xp[j + k, r]
        for r in range(R):
            xp[kd + j, r] = acc[r]
    for i in range(n - 1, -1, -1):                      # W x = D^-1 y, row i
        d = d2[i]
        for r in range(R):
            acc[r] = d * xp[kd + i, r]
        for k in range(1, kd + 1):
            rk = rows[i, k]
            for r in range(R):
                acc[r] -= rk * xp[kd + i + k, r]
        for r in range(R):
            xp[kd + i, r] = acc[r]
