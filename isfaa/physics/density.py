"""Summation density and the smoothing-length relation h = eta (m/rho)^(1/d).

rho_i = sum_j m_j W(r_ij, h_i) (gather, self included).  Used to initialise
(rho, h) consistently; during evolution density follows the continuity equation.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ..kernels.kernel import Kernel
from ..kernels.shapes import shape_f
from ..neighbours.cell_list import build_neighbour_list
from ..neighbours.geometry import separation


@nb.njit(cache=True, parallel=True)
def summation_density(pos, mass, h, offsets, indices, periods, kind, sigma):
    n, dim = pos.shape
    rho = np.empty(n)
    for i in nb.prange(n):
        dx = np.empty(dim)
        hi = h[i]
        s = mass[i] * shape_f(kind, dim, 0.0)
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            s += mass[j] * shape_f(kind, dim, r / hi)
        rho[i] = sigma / hi**dim * s
    return rho


def smoothing_length(mass: np.ndarray, rho: np.ndarray, eta: float, dim: int) -> np.ndarray:
    """h = eta (m / rho)^(1/d)."""
    return eta * (mass / rho) ** (1.0 / dim)


DAMPED_AFTER = 20  # consistent_density: rounds of the plain fixed point before every update is damped


def consistent_density(pos, mass, h0, kernel: Kernel, eta: float, periods, lo,
                       tol: float = 1e-8, max_iter: int = 100):
    """Iterate rho = sum m W(h), h = eta (m/rho)^(1/d) to a fixed point; return (rho, h).

    Raises RuntimeError if the relative change in h does not drop below ``tol``.
    """
    h = np.array(h0, dtype=np.float64)
    skin = 0.3
    nl = build_neighbour_list(pos, h, periods, lo, skin=skin)
    last = np.zeros_like(h)
    for it in range(max_iter):
        if not nl.still_valid(pos, h, periods):
            nl = build_neighbour_list(pos, h, periods, lo, skin=skin)
        rho = summation_density(pos, mass, h, nl.offsets, nl.indices, periods, kernel.kind, kernel.sigma)
        h_new = smoothing_length(mass, rho, eta, kernel.dim)
        change = np.max(np.abs(h_new / h - 1.0))
        step = h_new - h
        # damped update: the plain fixed point oscillates where density gradients are steep;
        # and at a star's sparse surface a particle can settle into a 2-cycle (the
        # 16000-particle lattice star stalled at a change of 1.7e-7), so after DAMPED_AFTER
        # rounds a particle whose update reversed its last one takes half of it (a 2-cycle's
        # slope -1 becomes 0; monotone convergence is left as it is)
        if change > 0.05:
            step = 0.5 * step
        elif it >= DAMPED_AFTER:
            step = np.where(step * last < 0.0, 0.5 * step, step)
        h, last = h + step, step
        if change < tol:
            return rho, h_new
    raise RuntimeError(f"smoothing lengths did not converge (last relative change {change:.2e})")
