"""The constrained time warp of "Search and Mapping": path nodes 0..n-1 onto clip frames.

A warp f (n,) must satisfy
  1. boundary: f(0) = a and f(n-1) = b (the segment's first and last clip frames);
  2. monotone: f(t) <= f(t+1);
  3. slope: lo <= f(t+1) - f(t) <= hi, lo = 0.8 (b-a)/(n-1), hi = 1.2 (b-a)/(n-1).

The fit is Levenberg-Marquardt (``scipy.optimize.least_squares(method="lm")``) on a
parametrisation that cannot break the constraints ("stick breaking"): the first n-2 steps
are chosen in turn, each inside the interval that still leaves the remaining steps a
feasible budget, and the last step takes what is left,

    L_i = max(lo, R_i - (m_i - 1) hi),   U_i = min(hi, R_i - (m_i - 1) lo),
    step_i = L_i + (U_i - L_i) sigmoid(u_i),   R_(i+1) = R_i - step_i,

with R_0 = b - a and m_i = n - 1 - i steps left.  u = 0 is the uniform warp.  Every u in
R^(n-2) gives a warp that meets all three constraints exactly, so the solver needs no bounds.

The Jacobian is analytic.  With alpha_i = d step_i / d R_i (0, sigma or 1 - sigma, or 1 by
which bound binds) and beta_i = (U_i - L_i) sigma_i (1 - sigma_i):

    d f_t / d u_k = beta_k * prod_(k < j < t) (1 - alpha_j)   for k < t, else 0,

and the residuals' Jacobian is that times the slope of each node's aligned distance along the
clip (:func:`humo.blend.alignment.centred_distance_slope`).

Cost: the stick-breaking recursion runs on Python floats (tens of steps), the clip frames are
centred once per fit, and the residuals and the Jacobian at one point share one evaluation
(minpack asks for both).  :func:`energy_lower_bound` bounds the energy of every warp onto a
segment from below without a fit, so a search can skip the segments that cannot win.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares
from scipy.special import expit

from humo.blend.alignment import Centred, centred_distance_slope


class Warp(NamedTuple):
    f: np.ndarray        # (n,) clip frame of each node (fractional, in the clip's full rate)
    energy: float        # sum over nodes of the mean squared aligned distance [m²]
    rms: np.ndarray      # (n,) RMS point distance of each node to its warped frame [m]
    evaluations: int     # residual evaluations of the solver


def slope_bounds(a: float, b: float, n: int, slope: tuple[float, float] = (0.8, 1.2)) -> tuple[float, float]:
    """(lo, hi) step bounds [frames] of an n-node warp onto frames [a, b]."""
    mean = (b - a) / (n - 1)
    return slope[0] * mean, slope[1] * mean


def warp_of(u: np.ndarray, a: float, b: float, lo: float, hi: float,
            jacobian: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Warp f (n,) of parameters u (n-2,), and, when asked, df/du (n, n-2)."""
    u = np.asarray(u, float)
    n = len(u) + 2
    sig = expit(u)
    # Sequential by construction; n is the node count (tens), so the loop runs on Python
    # floats (a numpy scalar operation costs ten times as much).
    lo, hi = float(lo), float(hi)
    steps = [0.0] * (n - 1)
    alpha = [0.0] * (n - 2)
    width = [0.0] * (n - 2)
    R = float(b) - float(a)
    for i, s in enumerate(sig.tolist()):
        m1 = n - 2 - i                      # steps left after this one
        r_lo, r_hi = R - m1 * hi, R - m1 * lo
        L = lo if lo >= r_lo else r_lo
        U = hi if hi <= r_hi else r_hi
        if U < L:                           # rounding can cross them by an ulp at a tight budget
            U = L
        st = L + (U - L) * s
        steps[i] = st
        alpha[i] = (1.0 - s if r_lo > lo else 0.0) + (s if r_hi < hi else 0.0)
        width[i] = U - L
        R -= st
    steps[-1] = R
    f = np.empty(n)
    f[0] = 0.0
    np.cumsum(steps, out=f[1:])
    f += a
    f[-1] = b
    if not jacobian:
        return f, None
    beta = np.asarray(width) * sig * (1.0 - sig)
    # G[k, j] = prod_(k < j' <= j) (1 - alpha_j') for j >= k, by one cumulative product per row;
    # d f_t / d u_k = beta_k G[k, t - 1] for k < t <= n-2 (f_(n-1) = b is fixed).
    m = n - 2
    upper = np.arange(m)[None, :] > np.arange(m)[:, None]
    G = np.cumprod(np.where(upper, 1.0 - np.asarray(alpha)[None, :], 1.0), axis=1)
    J = np.zeros((n, m))
    J[1:n - 1] = np.tril(G.T) * beta[None, :]
    return f, J


def fit_warp(M: Centred, P: np.ndarray, first: int, a: float, b: float,
             slope: tuple[float, float] = (0.8, 1.2), max_evaluations: int | None = None,
             u0: np.ndarray | None = None) -> Warp:
    """Fit the warp of n nodes M (centred clouds, n rows) onto clip frames [a, b].

    P (F, K, 3): the clip's point clouds of frames first..first+F-1 (full rate); a, b are
    clip frame numbers inside that range.  ``u0`` (n-2,): the solver's start (default 0,
    the uniform warp).  Returns the warp that minimises the sum of the aligned distances
    (the paper's energy E), met exactly at the ends.
    """
    n = M.h.shape[0]
    lo, hi = slope_bounds(a, b, n, slope)
    last = len(P) - 1
    Ph = P[..., :2] - P[..., :2].mean(axis=1, keepdims=True)   # centred once (centring is linear)
    Pz = P[..., 2]
    memo: dict = {}  # minpack asks for the Jacobian at the point it just evaluated

    def evaluate(u):
        key = u.tobytes()
        if key not in memo:
            f, _ = warp_of(u, a, b, lo, hi)
            x = np.clip(f - first, 0.0, last)
            i0 = np.minimum(np.floor(x).astype(int), max(last - 1, 0))
            i1 = np.minimum(i0 + 1, last)
            w = x - i0
            h0, z0 = Ph[i0], Pz[i0]
            dh, dz = Ph[i1] - h0, Pz[i1] - z0
            bh = h0 + w[:, None, None] * dh
            bz = z0 + w[:, None] * dz
            d, dd = centred_distance_slope(M, bh, bz, dh, dz)
            memo.clear()
            memo[key] = (d, dd)
        return memo[key]

    def residuals(u):
        return np.sqrt(evaluate(u)[0][1:-1])

    def jac(u):
        d, dd = evaluate(u)
        _, J = warp_of(u, a, b, lo, hi, jacobian=True)
        r = np.sqrt(np.maximum(d, 1e-18))
        return (dd / (2.0 * r))[1:-1, None] * J[1:-1]

    evaluations = 0
    if n <= 2:
        f = np.array([a, b], float)[:n]
    else:
        start = np.zeros(n - 2) if u0 is None else np.asarray(u0, float)
        sol = least_squares(residuals, start, jac=jac, method="lm",
                            max_nfev=max_evaluations or 30 * n)
        f, _ = warp_of(sol.x, a, b, lo, hi)
        evaluations = int(sol.nfev)
    x = np.clip(f - first, 0.0, last)
    i0 = np.minimum(np.floor(x).astype(int), max(last - 1, 0))
    i1 = np.minimum(i0 + 1, last)
    w = x - i0
    d, _ = centred_distance_slope(M, (1 - w)[:, None, None] * Ph[i0] + w[:, None, None] * Ph[i1],
                                  (1 - w)[:, None] * Pz[i0] + w[:, None] * Pz[i1])
    return Warp(f, float(d.sum()), np.sqrt(d), evaluations)


def node_bands(a: float, b: float, n: int, slope: tuple[float, float] = (0.8, 1.2)) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) each (n,): the clip frames node t can reach under the three constraints,
    max(a + t lo, b - (n-1-t) hi) <= f(t) <= min(a + t hi, b - (n-1-t) lo)."""
    s_lo, s_hi = slope_bounds(a, b, n, slope)
    t = np.arange(n)
    return np.maximum(a + t * s_lo, b - (n - 1 - t) * s_hi), np.minimum(a + t * s_hi, b - (n - 1 - t) * s_lo)


def energy_lower_bound(D: np.ndarray, first: int, a: float, b: float,
                       slope: tuple[float, float] = (0.8, 1.2)) -> float:
    """A lower bound [m²] on the energy of every warp of n nodes onto frames [a, b]: the sum
    over nodes of the least distance to any frame of the node's band (:func:`node_bands`,
    widened to whole frames).  D (n, F): mean squared aligned distance of each node to the
    clip frames first..first+F-1 (full rate).  It ignores the coupling of the nodes, so it
    is cheap and near the fitted energy for short segments; it is a bound up to the
    interpolation between two frames 1/120 s apart (a warp may sit between them)."""
    n, F = D.shape
    lo, hi = node_bands(a, b, n, slope)
    cols = np.arange(F)[None, :] + first
    inside = (cols >= np.floor(lo)[:, None]) & (cols <= np.ceil(hi)[:, None])
    return float(np.where(inside, D, np.inf).min(axis=1).sum())
