"""The grad-h terms of adaptive softening (Price & Monaghan 2007, MNRAS 374, 1347).

With eps_i = h_i = eta (m_i/rho_i)^(1/d) the pair potential psi(r_ij, eps_ij),
eps_ij = (eps_i + eps_j)/2, changes as the density does, and
E_pot = 1/2 sum_i sum_{j != i} m_i m_j psi_ij is conserved by the equations of motion only
with the force that returns that change:

    dE_pot/dt |_h = sum_k dE_pot/dh_k dh_k/dt,   dE_pot/dh_k = 1/2 m_k Z_k,
    Z_k = sum_j m_j d psi(r_kj, eps_kj)/d eps       (G included; zero beyond the softening),
    dh_k/dt = (dh/drho)_k drho_k/dt = (dh/drho)_k / Omega_k sum_j m_j v_kj . grad_k W_kj(h_k)

(the continuity equation of ``terms/continuity.py``), which the acceleration

    a_i = -1/2 sum_j m_j [zeta_i/Omega_i grad_i W_ij(h_i) + zeta_j/Omega_j grad_i W_ij(h_j)],
    zeta_k = (dh/drho)_k Z_k = -h_k/(d rho_k) Z_k,

cancels exactly (their zeta term).  It has the form of the
pressure force with P/(Omega rho^2) -> zeta/(2 Omega), i.e. a (negative) pseudo-pressure
P_zeta = zeta rho^2 / 2, so the pressure term's loops evaluate it.  The self-interaction is
not in E_pot (``direct.py``), so not in Z either.  3D: psi = G p, p = -Phi(q)/eps inside,
d p/d eps = (Phi - M/q)/eps^2 = -(p + f r^2)/eps; 2D: p = 2 (ln eps + Psi(q)),
d p/d eps = 2 (1 - M)/eps = (2 - f r^2)/eps (``pair_law.softened_pair``'s f, p).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ...neighbours.geometry import separation
from .pair_law import softened_pair


@nb.njit(cache=True, parallel=True)
def softening_pseudo_pressure(pos, mass, rho, h, offsets, indices, periods, g_const, force_tab, pot_tab,
                              pot_slope, q_max, out):
    """P_zeta_i = zeta_i rho_i^2 / 2 = -G h_i rho_i Z_i / (2 d) into ``out`` (Z_i over the pair list)."""
    n, dim = pos.shape
    for i in nb.prange(n):
        dx = np.empty(dim)
        z = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            ep = 0.5 * (h[i] + h[j])
            if r2 >= (q_max * ep) ** 2:
                continue
            f, p = softened_pair(r2, ep, dim, force_tab, pot_tab, pot_slope, q_max)
            dp_de = -(p + f * r2) / ep if dim == 3 else (2.0 - f * r2) / ep
            z += mass[j] * dp_de
        out[i] = -g_const * h[i] * rho[i] * z / (2.0 * dim)
