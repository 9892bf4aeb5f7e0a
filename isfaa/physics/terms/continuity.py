"""Continuity equation (seed eq. 1) in its gather form with the grad-h factor:

    drho_i/dt = (1/Omega_i) sum_j m_j (v_i - v_j) . grad_i W(r_ij, h_i)

the time derivative of the summation density including the change of h_i = eta (m/rho)^(1/d),
so the evolved density stays consistent with sum_j m_j W(r_ij, h_i).  Without it (or with
the pair-averaged kernel W~) the density of a particle in an expanding void decouples
from its neighbours and runs through zero: seen in the Sedov test.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..jacobian import kernel_gradient_derivs
from ...neighbours.geometry import separation


@nb.njit(cache=True, parallel=True)
def continuity_rate(pos, vel, mass, grad_own, omega, offsets, indices, periods, drho):
    n, dim = pos.shape
    for i in nb.prange(n):
        dx = np.empty(dim)
        acc = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            separation(pos, i, j, periods, dx)
            vdotr = 0.0
            for a in range(dim):
                vdotr += (vel[i, a] - vel[j, a]) * dx[a]
            acc += mass[j] * vdotr * grad_own[e]
        drho[i] += acc / omega[i]


@dataclass(frozen=True)
class Continuity:
    """Density evolved by the continuity equation."""

    name: str = "continuity"
    needs_eos: bool = False

    def add(self, ctx, rates) -> None:
        p = ctx.particles
        continuity_rate(p.pos, p.vel, p.mass, ctx.grad_own, ctx.omega, ctx.offsets, ctx.indices, ctx.periods, rates.drho)

    def add_jacobian(self, ctx, jac, dxdv: float) -> None:
        p, k = ctx.particles, ctx.kernel
        continuity_jacobian(p.pos, p.vel, p.mass, p.rho, p.h, ctx.omega, ctx.offsets, ctx.indices, ctx.periods,
                            k.kind, k.sigma, dxdv, jac.blocks, jac.diag_slot, jac.pair_slot)
        if ctx.omega_derivs is not None:  # drho_i/dt = S_i / Omega_i: d/dOmega_i = -(drho_i/dt) / Omega_i
            drho = np.zeros(p.n)
            continuity_rate(p.pos, p.vel, p.mass, ctx.grad_own, ctx.omega, ctx.offsets, ctx.indices, ctx.periods, drho)
            ctx.omega_coef[:, p.dim + 1] -= drho / ctx.omega  # chained in Physics.add_jacobian


@nb.njit(cache=True, parallel=True)
def continuity_jacobian(pos, vel, mass, rho, h, omega, offsets, indices, periods, kind, sigma,
                        dxdv, blocks, diag_slot, pair_slot):
    """d(drho_i/dt)/d(v_i, v_j, rho_i) at fixed Omega_i (dh/drho = -h/(d rho)); the Omega_i
    part is added by ``add_omega_chain_rule`` when grad-h is on."""
    n, dim = pos.shape
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        own = np.zeros(dim + 2)  # row rho of particle i's own block, summed in registers
        inv_om = 1.0 / omega[i]
        dh = -h[i] / (dim * rho[i])
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            g, g_r, g_h = kernel_gradient_derivs(kind, dim, sigma, r, h[i])
            if g == 0.0 and g_r == 0.0:
                continue
            w = 0.0
            for a in range(dim):
                w += (vel[i, a] - vel[j, a]) * dx[a]
            mj = mass[j] * inv_om
            sj = pair_slot[e]
            for b in range(dim):
                d = mj * (dx[b] * g + dxdv * ((vel[i, b] - vel[j, b]) * g + (w * g_r * dx[b] / r if r > 0 else 0.0)))
                own[b] += d
                blocks[sj, ir, b] -= d
            own[ir] += mj * w * g_h * dh
        di = diag_slot[i]
        for b in range(dim + 2):
            blocks[di, ir, b] += own[b]
