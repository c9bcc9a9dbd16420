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
clip (:func:`humo.blend.alignment.paired_distance_slope`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares
from scipy.special import expit

from humo.blend.alignment import Centred, paired_distance_slope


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
    steps = np.empty(n - 1)
    alpha = np.empty(n - 2)
    beta = np.empty(n - 2)
    R = b - a
    for i in range(n - 2):  # sequential by construction; n is the node count (tens)
        m = n - 1 - i
        r_lo, r_hi = R - (m - 1) * hi, R - (m - 1) * lo
        L, U = max(lo, r_lo), min(hi, r_hi)
        U = max(U, L)  # rounding can cross them by an ulp at a tight budget
        steps[i] = L + (U - L) * sig[i]
        alpha[i] = (r_lo > lo) * (1.0 - sig[i]) + (r_hi < hi) * sig[i]
        beta[i] = (U - L) * sig[i] * (1.0 - sig[i])
        R -= steps[i]
    steps[-1] = R
    f = a + np.concatenate([[0.0], np.cumsum(steps)])
    f[-1] = b
    if not jacobian:
        return f, None
    # G[k, j] = prod_(k < j' <= j) (1 - alpha_j'), by one cumulative product per row.
    gamma = np.where(np.arange(n - 2)[None, :] > np.arange(n - 2)[:, None], 1.0 - alpha[None, :], 1.0)
    G = np.cumprod(gamma, axis=1)  # (n-2 rows k, n-2 columns j)
    t = np.arange(n)[:, None]
    k = np.arange(n - 2)[None, :]
    # f_t depends on u_k for k < t <= n-2 (f_(n-1) = b is fixed).
    prod = np.ones((n, n - 2))
    inner = (t >= k + 2) & (t <= n - 2)
    rows, cols = np.nonzero(inner)
    prod[rows, cols] = G[cols, rows - 1]
    J = np.where((t > k) & (t <= n - 2), beta[None, :] * prod, 0.0)
    return f, J


def fit_warp(M: Centred, P: np.ndarray, first: int, a: float, b: float,
             slope: tuple[float, float] = (0.8, 1.2), max_evaluations: int | None = None) -> Warp:
    """Fit the warp of n nodes M (centred clouds, n rows) onto clip frames [a, b].

    P (F, K, 3): the clip's point clouds of frames first..first+F-1 (full rate); a, b are
    clip frame numbers inside that range.  Returns the warp that minimises the sum of the
    aligned distances (the paper's energy E), met exactly at the ends.
    """
    n = M.h.shape[0]
    lo, hi = slope_bounds(a, b, n, slope)
    last = len(P) - 1

    def clouds(f):
        x = np.clip(f - first, 0.0, last)
        i0 = np.minimum(np.floor(x).astype(int), max(last - 1, 0))
        i1 = np.minimum(i0 + 1, last)
        w = (x - i0)[:, None, None]
        return (1.0 - w) * P[i0] + w * P[i1], P[i1] - P[i0]

    def residuals(u):
        f, _ = warp_of(u, a, b, lo, hi)
        C, _ = clouds(f)
        d, _ = paired_distance_slope(M, C, np.zeros_like(C))
        return np.sqrt(d[1:-1])

    def jac(u):
        f, J = warp_of(u, a, b, lo, hi, jacobian=True)
        C, dC = clouds(f)
        d, dd = paired_distance_slope(M, C, dC)
        r = np.sqrt(np.maximum(d, 1e-18))
        return (dd / (2.0 * r))[1:-1, None] * J[1:-1]

    if n <= 2:
        f = np.array([a, b], float)[:n]
    else:
        sol = least_squares(residuals, np.zeros(n - 2), jac=jac, method="lm",
                            max_nfev=max_evaluations or 30 * n)
        f, _ = warp_of(sol.x, a, b, lo, hi)
        evaluations = int(sol.nfev)
    C, _ = clouds(f)
    d, _ = paired_distance_slope(M, C, np.zeros_like(C))
    return Warp(f, float(d.sum()), np.sqrt(d), evaluations if n > 2 else 0)
