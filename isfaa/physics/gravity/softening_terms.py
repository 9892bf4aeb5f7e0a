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
d p/d eps = (Phi - M/q)/eps^2; 2D: p = 2 (ln eps + Psi(q)), d p/d eps = 2 (1 - M)/eps
(``softening.py``'s table of Phi - M/q or 2 (1 - M), cubic Hermite with its exact slope).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ...neighbours.geometry import separation
from .pair_law import _lookup_hermite


@nb.njit(cache=True, parallel=True)
def softening_sums(pos, mass, h, offsets, indices, periods, g_const, eps_tab, eps_slope, q_max, z, dz_dh):
    """Z_i = sum_j m_j G dpsi(r_ij, eps_ij)/deps over the pair list into ``z`` and, where
    ``dz_dh`` has one entry per particle (the Jacobian), dZ_i/dh_i = sum_j m_j G D_e/2 into it."""
    n, dim = pos.shape
    with_dh = dz_dh.size == n
    for i in nb.prange(n):
        dx = np.empty(dim)
        zi = 0.0
        di = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            ep = 0.5 * (h[i] + h[j])
            if r2 >= (q_max * ep) ** 2:
                continue
            r = np.sqrt(r2)
            t = _lookup_hermite(eps_tab, eps_slope, r / ep, q_max)
            zi += mass[j] * (t / (ep * ep) if dim == 3 else t / ep)
            if with_dh:
                di += 0.5 * mass[j] * _dpsi_deps_derivatives(r, ep, dim, eps_tab, eps_slope, q_max)[1]
        z[i] = g_const * zi
        if with_dh:
            dz_dh[i] = g_const * di


@nb.njit(cache=True, inline="always")
def _hermite_slope(table, slope, q, q_max):
    """d/dq of ``pair_law._lookup_hermite`` (the interpolant itself, as finite differences see it)."""
    step = q_max / (table.size - 1)
    k = min(int(q / step), table.size - 2)
    t = q / step - k
    return ((6 * t * t - 6 * t) * table[k] / step + (3 * t * t - 4 * t + 1) * slope[k]
            + (6 * t - 6 * t * t) * table[k + 1] / step + (3 * t * t - 2 * t) * slope[k + 1])


@nb.njit(cache=True, inline="always")
def _dpsi_deps_derivatives(r, ep, dim, eps_tab, eps_slope, q_max):
    """(D_r, D_e) of D = d p/d eps = T(q)/eps^(d-1): D_r = T'/eps^d, D_e = -((d-1) T + q T')/eps^d."""
    q = r / ep
    t = _lookup_hermite(eps_tab, eps_slope, q, q_max)
    tp = _hermite_slope(eps_tab, eps_slope, q, q_max)
    scale = ep ** dim
    return tp / scale, -((dim - 1) * t + q * tp) / scale


@nb.njit(cache=True, parallel=True)
def softening_z_jacobian(pos, mass, rho, h, omega, grad_own, grad_nbr, offsets, indices, periods, g_const,
                         eps_tab, eps_slope, q_max, s_h, dxdv, blocks, diag_slot, pair_slot):
    """The pseudo-pressure force's dependence on Z (A_k = P_zeta_k/(Omega_k rho_k^2) = c_k Z_k,
    c_k = -h_k/(2 d Omega_k rho_k), G in Z), added to the blocks of the Newton matrix:

      own side, a_i = -A_i sum_j m_j G_i r_ij: Z_i through x_i, x_j, rho_i and rho_j
        (dZ_i/dx_j = -m_j D_r r_ij/r, dZ_i/dh_j = m_j D_e/2, dZ_i/dh_i = sum_j m_j D_e/2);
      neighbour side, -m_j A_j G_j r_ij: Z_j through rho_j (all of it), rho_i and the pair's
        own share of the positions (dZ_j/dx_i = -dZ_j/dx_j|pair = m_i D_r r_ij/r).

    Z_j's dependence on j's other neighbours (second ring) is left out, as Omega_j's in the
    pressure term, so translations stay exact.  ``s_h``: dZ_k/dh_k
    (``softening_sums``); dh/drho = -h/(d rho)."""
    n, dim = pos.shape
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        f_own = np.zeros(dim)    # -sum_j m_j G_i r_ij
        dz_dx = np.zeros(dim)    # dZ_i/dx_i
        c_i = -h[i] / (2.0 * dim * omega[i] * rho[i])
        dh_i = -h[i] / (dim * rho[i])
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            ep = 0.5 * (h[i] + h[j])
            for a in range(dim):
                f_own[a] -= mass[j] * grad_own[e] * dx[a]
            if r2 < (q_max * ep) ** 2 and r2 > 0.0:
                r = np.sqrt(r2)
                d_r = _dpsi_deps_derivatives(r, ep, dim, eps_tab, eps_slope, q_max)[0]
                for b in range(dim):
                    dz_dx[b] += g_const * mass[j] * d_r * dx[b] / r
        own = np.zeros((dim, dim + 2))
        for a in range(dim):
            for b in range(dim):
                own[a, b] += c_i * f_own[a] * dz_dx[b] * dxdv
            own[a, ir] += c_i * f_own[a] * s_h[i] * dh_i
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            sj = pair_slot[e]
            dh_j = -h[j] / (dim * rho[j])
            c_j = -h[j] / (2.0 * dim * omega[j] * rho[j])
            for a in range(dim):  # Z_j through rho_j: wherever G_j != 0, inside the softening or not
                blocks[sj, a, ir] -= mass[j] * grad_nbr[e] * dx[a] * c_j * s_h[j] * dh_j
            ep = 0.5 * (h[i] + h[j])
            if r2 >= (q_max * ep) ** 2 or r2 == 0.0:
                continue
            r = np.sqrt(r2)
            d_r, d_e = _dpsi_deps_derivatives(r, ep, dim, eps_tab, eps_slope, q_max)
            d_r *= g_const
            d_e *= g_const
            for a in range(dim):
                nbr = -mass[j] * grad_nbr[e] * dx[a] * c_j  # d a_i / d Z_j
                blocks[sj, a, ir] += c_i * f_own[a] * 0.5 * mass[j] * d_e * dh_j
                own[a, ir] += nbr * 0.5 * mass[i] * d_e * dh_i
                for b in range(dim):
                    t_own = -c_i * f_own[a] * mass[j] * d_r * dx[b] / r * dxdv
                    t_nbr = nbr * mass[i] * d_r * dx[b] / r * dxdv
                    blocks[sj, a, b] += t_own - t_nbr
                    own[a, b] += t_nbr
        di = diag_slot[i]
        for a in range(dim):
            for b in range(dim + 2):
                blocks[di, a, b] += own[a, b]
