"""Pressure force and pdV work (seed eqs. 2-3 without viscosity) in the grad-h form of
Springel & Hernquist (2002, MNRAS 333, 649, eqs. 7-8):

dv_i/dt = - sum_j m_j [P_i/(Omega_i rho_i^2) grad_i W(h_i) + P_j/(Omega_j rho_j^2) grad_i W(h_j)]
du_i/dt =   P_i/(Omega_i rho_i^2) sum_j m_j (v_i - v_j) . grad_i W(h_i) = P_i/rho_i^2 drho_i/dt

Pair forces are antisymmetric (momentum exact) and the heating matches the continuity
equation term by term (adiabatic flow keeps P/rho^gamma; total energy exact in time).
"""
from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ...kernels.shapes import shape_df_over_q, shape_dg
from ..jacobian import kernel_gradient_derivs
from ...neighbours.geometry import separation


@nb.njit(cache=True, parallel=True)
def pressure_rates(pos, vel, mass, rho, pressure, omega, grad_own, grad_nbr, offsets, indices, periods,
                   acc, du, heating=True):
    """Add the force to ``acc`` and, with ``heating``, the pdV work to ``du`` (``heating=False``:
    a pseudo-pressure that does no work on u, ``gravity/softening_terms.py``)."""
    n, dim = pos.shape
    for i in nb.prange(n):
        dx = np.empty(dim)
        a_i = np.zeros(dim)
        pi = pressure[i] / (omega[i] * rho[i] * rho[i])
        work = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            separation(pos, i, j, periods, dx)
            coef = mass[j] * (pi * grad_own[e] + pressure[j] / (omega[j] * rho[j] * rho[j]) * grad_nbr[e])
            vdotr = 0.0
            for a in range(dim):
                a_i[a] -= coef * dx[a]
                vdotr += (vel[i, a] - vel[j, a]) * dx[a]
            work += mass[j] * grad_own[e] * vdotr
        for a in range(dim):
            acc[i, a] += a_i[a]
        if heating:
            du[i] += pi * work


@dataclass(frozen=True)
class PressureForce:
    """Pressure gradient force and the matching compressional heating."""

    name: str = "pressure"
    needs_eos: bool = True

    def add(self, ctx, rates) -> None:
        p = ctx.particles
        pressure_rates(p.pos, p.vel, p.mass, p.rho, ctx.eos_state.pressure, ctx.omega, ctx.grad_own, ctx.grad_nbr,
                       ctx.offsets, ctx.indices, ctx.periods, rates.acc, rates.du)

    def add_jacobian(self, ctx, jac, dxdv: float) -> None:
        p, k, s = ctx.particles, ctx.kernel, ctx.eos_state
        pressure_jacobian(p.pos, p.vel, p.mass, p.rho, p.h, ctx.omega, s.pressure, s.dp_drho, s.dp_du,
                          ctx.offsets, ctx.indices, ctx.periods, k.kind, k.sigma, dxdv,
                          jac.blocks, jac.diag_slot, jac.pair_slot)
        if ctx.omega_derivs is not None:  # its d/dOmega_i goes to ctx.omega_coef (Physics.add_jacobian)
            pressure_omega_terms(p.pos, p.vel, p.mass, p.rho, p.h, s.pressure, ctx.omega, ctx.grad_own, ctx.grad_nbr,
                                 ctx.omega_derivs[0], ctx.offsets, ctx.indices, ctx.periods, k.kind, k.sigma, dxdv,
                                 ctx.omega_coef, jac.blocks, jac.diag_slot, jac.pair_slot)


@nb.njit(cache=True, parallel=True)
def pressure_omega_terms(pos, vel, mass, rho, h, pressure, omega, grad_own, grad_nbr, dom_drho, offsets, indices,
                         periods, kind, sigma, dxdv, coef, blocks, diag_slot, pair_slot, heating=True):
    """The grad-h factors' part of the pressure Jacobian.  With A = P/(Omega rho^2):
    coef[i] += d(dv_i/dt, du_i/dt)/dOmega_i = -(own-side acceleration, heating)/Omega_i (for
    ``add_omega_chain_rule``); and, added here to blocks (i, i) and (i, j), a_i's dependence
    on Omega_j, R_ij = d(dv_i/dt)/dOmega_j = m_j A_j/Omega_j G_j r_ij, through rho_j and
    through the pair's own share of Omega_j, dOmega_j/dr_i = -dOmega_j/dr_j|pair
    = -C_j m_i sigma h_j^-(d+2) F'(r/h_j) r_ij/r (``pairs.omega_derivatives``).  Omega_j's
    dependence on j's other neighbours (second ring) is left out, so translations stay exact."""
    n, dim = pos.shape
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        a_own = np.zeros(dim)
        work = 0.0
        ai = pressure[i] / (omega[i] * rho[i] * rho[i])
        own = np.zeros((dim, dim))  # the velocity columns of particle i's own block, summed in registers
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            aj = pressure[j] / (omega[j] * rho[j] * rho[j])
            rij = mass[j] * aj / omega[j] * grad_nbr[e]  # times dx[a]
            sj = pair_slot[e]
            hj = h[j]
            qj = r / hj
            g = shape_df_over_q(kind, dim, qj)
            big_fp = (dim + 2) * qj * g + qj * qj * shape_dg(kind, dim, qj)
            kj = -hj / (dim * rho[j]) * mass[i] * sigma / hj ** (dim + 2) * big_fp / r if r > 0 else 0.0
            w = 0.0
            for a in range(dim):
                a_own[a] -= mass[j] * ai * grad_own[e] * dx[a]
                w += (vel[i, a] - vel[j, a]) * dx[a]
                blocks[sj, a, ir] += rij * dom_drho[j] * dx[a]
                for b in range(dim):
                    t = rij * dx[a] * kj * dx[b] * dxdv
                    own[a, b] += t
                    blocks[sj, a, b] -= t
            work += mass[j] * grad_own[e] * w
        di = diag_slot[i]
        for a in range(dim):
            for b in range(dim):
                blocks[di, a, b] += own[a, b]
            coef[i, a] -= a_own[a] / omega[i]
        if heating:
            coef[i, dim] -= ai * work / omega[i]


@nb.njit(cache=True, parallel=True)
def pressure_jacobian(pos, vel, mass, rho, h, omega, pressure, dp_drho, dp_du, offsets, indices, periods,
                      kind, sigma, dxdv, blocks, diag_slot, pair_slot, heating=True):
    """d(dv_i/dt, du_i/dt)/d(v, u, rho) of particles i and j, Omega held fixed (the u row only
    with ``heating``).

    With A = P/(Omega rho^2): dA/drho = P_rho/(Omega rho^2) - 2 P/(Omega rho^3), dA/du = P_u/(Omega rho^2);
    C = A_i G_i + A_j G_j,  d(C dx)/d dx = C I + (dC/dr) dx dx^T / r.
    """
    n, dim = pos.shape
    iu = dim
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        own = np.zeros((dim + 1, dim + 2))  # rows v, u of particle i's own block, summed in registers
        a_i = pressure[i] / (omega[i] * rho[i] ** 2)
        da_i_rho = dp_drho[i] / (omega[i] * rho[i] ** 2) - 2.0 * a_i / rho[i]
        da_i_u = dp_du[i] / (omega[i] * rho[i] ** 2)
        dh_i = -h[i] / (dim * rho[i])
        s_sum = 0.0  # sum_j m_j w G_i
        s_h = 0.0    # sum_j m_j w dG_i/dh
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            g_i, gr_i, gh_i = kernel_gradient_derivs(kind, dim, sigma, r, h[i])
            g_j, gr_j, gh_j = kernel_gradient_derivs(kind, dim, sigma, r, h[j])
            if g_i == 0.0 and g_j == 0.0 and gr_i == 0.0 and gr_j == 0.0:
                continue
            a_j = pressure[j] / (omega[j] * rho[j] ** 2)
            da_j_rho = dp_drho[j] / (omega[j] * rho[j] ** 2) - 2.0 * a_j / rho[j]
            da_j_u = dp_du[j] / (omega[j] * rho[j] ** 2)
            dh_j = -h[j] / (dim * rho[j])
            m = mass[j]
            sj = pair_slot[e]
            c = a_i * g_i + a_j * g_j
            c_r_over_r = (a_i * gr_i + a_j * gr_j) / r if r > 0 else 0.0
            w = 0.0
            for a in range(dim):
                w += (vel[i, a] - vel[j, a]) * dx[a]
            s_sum += m * w * g_i
            s_h += m * w * gh_i
            for a in range(dim):
                for b in range(dim):
                    d = m * dxdv * (c * (1.0 if a == b else 0.0) + c_r_over_r * dx[a] * dx[b])
                    own[a, b] -= d
                    blocks[sj, a, b] += d
                own[a, ir] -= m * (da_i_rho * g_i + a_i * gh_i * dh_i) * dx[a]
                own[a, iu] -= m * da_i_u * g_i * dx[a]
                blocks[sj, a, ir] -= m * (da_j_rho * g_j + a_j * gh_j * dh_j) * dx[a]
                blocks[sj, a, iu] -= m * da_j_u * g_j * dx[a]
            if heating:
                for b in range(dim):
                    v_b = vel[i, b] - vel[j, b]
                    d = a_i * m * (dx[b] * g_i + dxdv * (v_b * g_i + (w * gr_i * dx[b] / r if r > 0 else 0.0)))
                    own[iu, b] += d
                    blocks[sj, iu, b] -= d
        own[iu, ir] += da_i_rho * s_sum + a_i * s_h * dh_i
        own[iu, iu] += da_i_u * s_sum
        if not heating:
            own[iu, :] = 0.0
        di = diag_slot[i]
        for a in range(dim + 1):
            for b in range(dim + 2):
                blocks[di, a, b] += own[a, b]
