"""Kernel-consistent gravitational softening (Price & Monaghan 2007, MNRAS 374, 1347).

A particle is the kernel's mass distribution of scale eps (support 2 eps).  With the
dimensionless enclosed-mass fraction M(q), q = r/eps:
  3D (point masses):      g(r) = -G m M(q) / r^2,       M = int_0^q 4 pi s^2 sigma f(s) ds
                          phi  = -(G m / eps) Phi(q),   Phi = 1/2 + int_q^2 M/s^2 ds (q<2), 1/q
  2D (infinite lines):    g(r) = -2 G m M(q) / r,       M = int_0^q 2 pi s sigma f(s) ds
                          phi  = 2 G m (ln eps + Psi(q)), Psi = ln 2 - int_q^2 M/s ds (q<2), ln q
Tables on q in [0, 2] are built once per kernel by quadrature; the force factor M(q)/q^d
(finite at 0) is interpolated linearly, the potential by cubic Hermite with its exact
slope, so that -dphi/dr matches the force to ~1e-8.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.integrate import cumulative_simpson

from ...kernels.kernel import Kernel, kernel_w

N_NODES = 4097


@dataclass(frozen=True)
class SofteningTable:
    """Tabulated force factor M(q)/q^d and potential factor (Phi in 3D, Psi in 2D)."""

    dim: int
    q_max: float
    force: np.ndarray      # M(q) / q^dim on the nodes (finite at q = 0)
    potential: np.ndarray  # Phi(q) (3D) or Psi(q) (2D) on the nodes
    potential_slope: np.ndarray  # its derivative in q, for Hermite interpolation
    # d p/d eps of the pair potential p (``pair_law.softened_pair``) times eps^(d-1), a function of
    # q alone: Phi(q) - M(q)/q (3D), 2 (1 - M(q)) (2D); zero for q >= 2 (``softening_terms.py``)
    potential_eps_derivative: np.ndarray
    potential_eps_derivative_slope: np.ndarray  # its derivative in q, -4 pi q W(q, 1) in both


def _enclosed_mass(kernel: Kernel, q: np.ndarray) -> np.ndarray:
    fine = np.linspace(0.0, 2.0, 16 * (q.size - 1) + 1)
    fine_shell = 4.0 * np.pi * fine**2 if kernel.dim == 3 else 2.0 * np.pi * fine
    dens = kernel_w(kernel, fine, 1.0) * fine_shell
    mass = cumulative_simpson(dens, x=fine, initial=0.0)
    return mass[::16] / mass[-1]  # normalise exactly to 1 at q = 2 (kernel integral is 1 to 1e-12)


@lru_cache(maxsize=8)
def softening_table(kernel: Kernel) -> SofteningTable:
    """Build (once per kernel) the softened force/potential tables."""
    if kernel.dim not in (2, 3):
        raise ValueError(f"self-gravity is available in 2D and 3D, not {kernel.dim}D")
    q = np.linspace(0.0, kernel.support, N_NODES)
    mass = _enclosed_mass(kernel, q)
    d = kernel.dim
    force = np.empty_like(q)
    force[1:] = mass[1:] / q[1:] ** d
    # small q: M ~ (4 pi/3) sigma f(0) q^3 (3D), pi sigma f(0) q^2 (2D)
    force[0] = (4.0 * np.pi / 3.0 if d == 3 else np.pi) * kernel_w(kernel, 0.0, 1.0)
    integrand = force * q  # M/q^2 in 3D, M/q in 2D
    tail = cumulative_simpson(integrand[::-1], x=-q[::-1], initial=0.0)[::-1]  # int_q^2
    if d == 3:
        potential, slope = 1.0 / kernel.support + tail, -integrand
        eps_derivative = potential - force * q**2  # M/q = (M/q^3) q^2, 0 at q = 0
    else:
        potential, slope = np.log(kernel.support) - tail, integrand
        eps_derivative = 2.0 * (1.0 - mass)
    eps_slope = -4.0 * np.pi * q * kernel_w(kernel, q, 1.0)  # -M'/q (3D), -2 M' (2D)
    return SofteningTable(d, kernel.support, force, potential, slope, eps_derivative, eps_slope)
