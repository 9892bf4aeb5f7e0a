"""GMRES with right preconditioning, for Newton-Krylov.

Solves A x = b as A M^-1 u = b, x = M^-1 u, by Arnoldi with modified Gram-Schmidt and
Givens rotations, without restart (Saad 2003, Iterative Methods for Sparse Linear Systems,
alg. 9.5 and sec. 6.5.3).  With M on the right the least-squares residual that the
rotations update is the unpreconditioned |b - A x_k|, which is what the inexact-Newton
forcing term bounds (|F + J s| <= eta |F|; Eisenstat & Walker 1996), so the solve stops on
it without a product with A to check it.  SciPy's ``gmres`` preconditions on the left: it
stops on |M^-1 (b - A x_k)| (100x above the true residual at K = 1000 on the white dwarf,
``bench/newton_matrix.py``) and computes b - A x once more at the end, which with the
finite-difference J v of Newton-Krylov is one whole residual evaluation per Newton iteration.
"""
from __future__ import annotations

from typing import Callable

import numpy as np


def gmres_right(matvec: Callable, precond: Callable, b: np.ndarray, rtol: float,
                maxiter: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, history): x after the first k <= ``maxiter`` iterations whose least-squares
    residual |b - A x_k| <= rtol |b| (or at a breakdown, where the Krylov space holds the
    solution), and history[k - 1] = |b - A x_k| / |b| of every iteration.  ``precond`` must
    be a fixed linear operator (x is rebuilt as M^-1 (V y) with one more apply).  Costs k
    products with A and k + 1 preconditioner applies; keeps k + 1 vectors of b's size."""
    beta = float(np.linalg.norm(b))
    if beta == 0.0:
        return np.zeros_like(b), np.zeros(0)
    basis = [b / beta]
    hess = np.zeros((maxiter + 1, maxiter))
    cos, sin = np.zeros(maxiter), np.zeros(maxiter)
    g = np.zeros(maxiter + 1)  # the rotated right-hand side beta e_1
    g[0] = beta
    history = []
    for k in range(maxiter):
        w = matvec(precond(basis[k]))
        for i in range(k + 1):
            hess[i, k] = w @ basis[i]
            w = w - hess[i, k] * basis[i]
        h_next = float(np.linalg.norm(w))
        for i in range(k):  # the earlier rotations on the new column
            hess[i, k], hess[i + 1, k] = (cos[i] * hess[i, k] + sin[i] * hess[i + 1, k],
                                          -sin[i] * hess[i, k] + cos[i] * hess[i + 1, k])
        r = np.hypot(hess[k, k], h_next)
        cos[k], sin[k] = (hess[k, k] / r, h_next / r) if r > 0.0 else (1.0, 0.0)
        hess[k, k] = r
        g[k], g[k + 1] = cos[k] * g[k], -sin[k] * g[k]
        history.append(abs(g[k + 1]) / beta)
        if history[-1] <= rtol or h_next == 0.0:
            break
        basis.append(w / h_next)
    k = len(history)
    y = _back_substitute(hess[:k, :k], g[:k])
    u = np.zeros_like(b)
    for coef, v in zip(y, basis):
        u += coef * v
    return precond(u), np.asarray(history)


def _back_substitute(upper: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """y with upper @ y = rhs for the triangular R of the rotated Hessenberg matrix (a zero
    pivot, the breakdown of a singular A, leaves that component 0)."""
    y = np.zeros(rhs.size)
    for i in range(rhs.size - 1, -1, -1):
        if upper[i, i] != 0.0:
            y[i] = (rhs[i] - upper[i, i + 1:] @ y[i + 1:]) / upper[i, i]
    return y
