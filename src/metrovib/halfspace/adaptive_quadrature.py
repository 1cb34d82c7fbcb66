"""Vectorised adaptive Gauss–Kronrod (7/15) quadrature of vector-valued integrands on [a, b].

The integrand is called with all nodes of all panels that need evaluating at once, so an expensive
batched evaluation (a stack of stiffness solves) costs one call per refinement level.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["QuadInfo", "adaptive_gk", "integrate_to_infinity"]

# Kronrod 15-point nodes (positive half, last is 0) and weights; Gauss 7-point weights on the odd
# Kronrod nodes (QUADPACK qk15 constants).
_XK = np.array([0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                0.207784955007898467600689403773245, 0.0])
_WK = np.array([0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                0.204432940075298892414161999234649, 0.209482141084727828012999174891714])
_WG = np.array([0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                0.381830050505118944950369775488975, 0.417959183673469387755102040816327])
NODES = np.concatenate([-_XK[:-1], _XK[::-1]])                 # 15 nodes in (-1, 1)
W_KRONROD = np.concatenate([_WK[:-1], _WK[::-1]])
W_GAUSS = np.zeros(15)
W_GAUSS[[1, 3, 5, 9, 11, 13]] = np.concatenate([_WG[:-1], _WG[:-1][::-1]])
W_GAUSS[7] = _WG[-1]


@dataclass(frozen=True)
class QuadInfo:
    """Counters of an adaptive integration.

    Attributes
    ----------
    n_evals : int
        Integrand evaluations (wavenumber points).
    n_panels : int
        Final number of panels.
    upper : float
        Upper limit actually used [same unit as the variable].
    error : float
        Largest estimated error relative to the per-output scale (|I| floored, see ``adaptive_gk``).
    converged : bool
        True if ``error <= tol`` and the tail test passed.
    """

    n_evals: int
    n_panels: int
    upper: float
    error: float
    converged: bool


def _panel_rules(f, a, b):
    """Kronrod and Gauss estimates on panels [a_i, b_i]; returns (kron, err), shape (n_pan, n_out)."""
    half = 0.5 * (b - a)
    x = (0.5 * (a + b))[:, None] + half[:, None] * NODES[None, :]
    vals = f(x.ravel())
    vals = vals.reshape(x.shape + vals.shape[1:])                 # (n_pan, 15, n_out)
    kron = np.einsum("q,pq...->p...", W_KRONROD, vals) * half.reshape((-1,) + (1,) * (vals.ndim - 2))
    gauss = np.einsum("q,pq...->p...", W_GAUSS, vals) * half.reshape((-1,) + (1,) * (vals.ndim - 2))
    return kron, np.abs(kron - gauss)


def _scale(total, floor_rel):
    mag = np.abs(total)
    return np.maximum(mag, floor_rel * mag.max() if mag.size else 0.0) + 1e-300


def adaptive_gk(f, edges, tol, floor_rel=1e-3, max_evals=200_000, ref=None):
    """Integrate ``f`` over the panels delimited by ``edges`` with bisection until converged.

    Parameters
    ----------
    f : callable
        ``f(x)`` with ``x`` of shape (m,) returns an array of shape (m, n_out) (any trailing shape).
    edges : array_like, shape (n + 1,)
        Increasing initial panel edges.
    tol : float
        Relative tolerance: stop when every output's summed error estimate is at most
        ``tol * max(|I_j|, floor_rel * max_j |I_j|)``.
    floor_rel : float
        Floor of the per-output scale, relative to the largest output (outputs that are nearly zero
        by symmetry are then controlled in absolute terms).
    max_evals : int
        Evaluation budget.
    ref : ndarray, optional
        Absolute per-output scale to use when larger than this integral's own (tail chunks).

    Returns
    -------
    total : ndarray, shape (n_out,)
    info : QuadInfo
    """
    edges = np.asarray(edges, dtype=float)
    a, b = edges[:-1], edges[1:]
    kron, err = _panel_rules(f, a, b)
    n_evals = 15 * a.size
    length = edges[-1] - edges[0]
    while True:
        total = kron.sum(axis=0)
        scale = _scale(total, floor_rel) if ref is None else np.maximum(_scale(total, floor_rel), ref)
        rel_err = err / scale                                     # (n_pan, n_out)
        worst = float(rel_err.sum(axis=0).max()) if rel_err.size else 0.0
        if worst <= tol or n_evals >= max_evals:
            break
        panel_err = rel_err.reshape(rel_err.shape[0], -1).max(axis=1)
        split = panel_err > tol * (b - a) / length
        if not split.any():                                       # uniform-ish errors: split worst
            split = panel_err >= np.quantile(panel_err, 0.5)
        mid = 0.5 * (a[split] + b[split])
        na = np.concatenate([a[split], mid])
        nb = np.concatenate([mid, b[split]])
        k_new, e_new = _panel_rules(f, na, nb)
        n_evals += 15 * na.size
        a = np.concatenate([a[~split], na])
        b = np.concatenate([b[~split], nb])
        kron = np.concatenate([kron[~split], k_new])
        err = np.concatenate([err[~split], e_new])
    return total, QuadInfo(n_evals=n_evals, n_panels=int(a.size), upper=float(edges[-1]),
                           error=worst, converged=worst <= tol)


def integrate_to_infinity(f, edges, tol, tail_width, floor_rel=1e-3, max_evals=400_000,
                          max_doublings=16, cap=np.inf, ref=None):
    """Integrate over [edges[0], inf): adaptive on ``edges``, then tail chunks until negligible.

    Chunks ``[U, 2U]`` (cut into initial panels no wider than ``tail_width``) are added until two
    successive chunks each contribute less than ``tol`` times the running scale of every output,
    or until ``U >= cap`` (a limit beyond which the caller knows the integrand is negligible).
    ``ref`` (same shape as the result) is a known part of the final answer added by the caller
    (e.g. a subtracted static term): errors are measured against ``max(|total|, |ref|)``.

    Returns
    -------
    total : ndarray
    info : QuadInfo
        ``upper`` is the last upper limit; ``converged`` also requires the tail test to pass.
    """
    def scale_of(total):
        own = _scale(total, floor_rel)
        return own if ref is None else np.maximum(own, _scale(np.abs(ref) + 0 * total, floor_rel))

    total, info = adaptive_gk(f, edges, tol, floor_rel, max_evals,
                              ref=None if ref is None else _scale(np.asarray(ref), floor_rel))
    n_evals, n_panels, worst = info.n_evals, info.n_panels, info.error
    upper = float(edges[-1])
    small, tail_ok = 0, False
    for _ in range(max_doublings):
        if upper >= cap:
            tail_ok = True
            break
        if n_evals >= max_evals:
            break
        new_upper = 2.0 * upper
        n = max(4, int(np.ceil((new_upper - upper) / tail_width)))
        chunk, ci = adaptive_gk(f, np.linspace(upper, new_upper, n + 1), tol, floor_rel,
                                max(15 * n, max_evals - n_evals), ref=scale_of(total))
        n_evals += ci.n_evals
        n_panels += ci.n_panels
        worst = max(worst, ci.error)
        total = total + chunk
        upper = new_upper
        small = small + 1 if np.all(np.abs(chunk) <= tol * scale_of(total)) else 0
        if small == 2:
            tail_ok = True
            break
    return total, QuadInfo(n_evals=n_evals, n_panels=n_panels, upper=upper, error=worst,
                           converged=(worst <= tol) and tail_ok)
