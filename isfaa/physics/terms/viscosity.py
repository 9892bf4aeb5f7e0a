"""Monaghan artificial viscosity (Monaghan 1992, ARA&A 30, 543, eq. 4.2):

mu_ij = h_ij v_ij.r_ij / (r_ij^2 + eps h_ij^2)  if v_ij.r_ij < 0, else 0
Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij   (bars: pair averages)
dv_i/dt -= sum_j m_j Pi_ij grad_i W~_ij ;  du_i/dt += sum_j m_j Pi_ij/2 v_ij.grad_i W~_ij
with the pair-averaged kernel gradient grad W~ = (grad W(h_i) + grad W(h_j))/2.

Optional Balsara (1995, J. Comput. Phys. 121, 357) switch multiplies Pi_ij by
(f_i + f_j)/2, f = |div v| / (|div v| + |curl v| + 1e-4 c/h), suppressing shear viscosity.

Optional per-particle alpha_i (``alpha_switch``, e.g. Cullen & Dehnen 2010): Pi_ij is
multiplied by (alpha_i + alpha_j)/(2 alpha), i.e. alpha_ij = (alpha_i + alpha_j)/2 and
beta_ij = beta alpha_ij / alpha (beta scales with alpha, as in Morris & Monaghan 1997).
Both factors are held fixed in the Jacobian.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ..jacobian import kernel_gradient_derivs
from ...neighbours.geometry import separation


@nb.njit(cache=True, parallel=True)
def velocity_div_curl(pos, vel, mass, rho, grad_own, offsets, indices, periods):
    """SPH estimates div v_i = -1/rho_i sum_j m_j v_ij.grad_i W and |curl v_i| with
    curl v_i = -1/rho_i sum_j m_j v_ij x grad_i W (Monaghan 1992, ARA&A 30, 543)."""
    n, dim = pos.shape
    div_v = np.empty(n)
    curl_v = np.empty(n)
    for i in nb.prange(n):
        dx = np.zeros(3)
        div = 0.0
        c0 = c1 = c2 = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            separation(pos, i, j, periods, dx)
            w = mass[j] * grad_own[e]
            v0 = vel[i, 0] - vel[j, 0]
            v1 = vel[i, 1] - vel[j, 1] if dim > 1 else 0.0
            v2 = vel[i, 2] - vel[j, 2] if dim > 2 else 0.0
            div -= w * (v0 * dx[0] + v1 * dx[1] + v2 * dx[2])
            c0 -= w * (v1 * dx[2] - v2 * dx[1])
            c1 -= w * (v2 * dx[0] - v0 * dx[2])
            c2 -= w * (v0 * dx[1] - v1 * dx[0])
        div_v[i] = div / rho[i]
        curl_v[i] = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2) / rho[i]
    return div_v, curl_v


def balsara_factors(div_v, curl_v, cs, h):
    """f_i = |div v| / (|div v| + |curl v| + 1e-4 c/h) (Balsara 1995)."""
    adiv = np.abs(div_v)
    return adiv / (adiv + curl_v + 1e-4 * cs / h + 1e-300)


@nb.njit(cache=True, parallel=True)
def viscosity_rates(pos, vel, mass, rho, cs, h, switch, grad_own, grad_nbr, offsets, indices, periods,
                    alpha, beta, eps, acc, du, max_mu):
    n, dim = pos.shape
    for i in nb.prange(n):
        dx = np.empty(dim)
        a_i = np.zeros(dim)
        heat = 0.0
        mu_max = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            vdotr = 0.0
            for a in range(dim):
                vdotr += (vel[i, a] - vel[j, a]) * dx[a]
            gbar = 0.5 * (grad_own[e] + grad_nbr[e])
            if vdotr >= 0.0 or gbar == 0.0:
                continue
            hij = 0.5 * (h[i] + h[j])
            mu = hij * vdotr / (r2 + eps * hij * hij)
            cij = 0.5 * (cs[i] + cs[j])
            pij = 0.5 * (switch[i] + switch[j]) * (-alpha * cij * mu + beta * mu * mu) / (0.5 * (rho[i] + rho[j]))
            g = mass[j] * gbar * pij
            for a in range(dim):
                a_i[a] -= g * dx[a]
            heat += 0.5 * g * vdotr
            mu_max = max(mu_max, -mu)
        for a in range(dim):
            acc[i, a] += a_i[a]
        du[i] += heat
        max_mu[i] = max(max_mu[i], mu_max)


@dataclass(frozen=True)
class ArtificialViscosity:
    """Monaghan viscosity with constants alpha, beta, eps, an optional Balsara switch and
    an optional per-particle alpha switch (alpha is then its maximum)."""

    alpha: float = 1.0
    beta: float = 2.0
    eps: float = 0.01
    balsara: bool = False
    alpha_switch: object | None = None  # e.g. viscosity_switch.CullenDehnenSwitch
    name: str = "viscosity"
    needs_eos: bool = True

    def _factors(self, ctx, rates=None) -> np.ndarray:
        """Per-particle multiplier of Pi: Balsara f_i times alpha_i / alpha."""
        p = ctx.particles
        factor = np.ones(p.n)
        # the switch reads them after the step, from the step's final rates only
        record = rates is not None and self.alpha_switch is not None and ctx.record_switch
        if self.balsara or record:
            div_v, curl_v = self._div_curl(ctx)
            if record:
                rates.div_v, rates.curl_v = div_v, curl_v
            if self.balsara:
                factor = balsara_factors(div_v, curl_v, ctx.eos_state.sound_speed, p.h)
        if p.alpha is not None:  # alpha = 0 (viscosity off) leaves Pi = 0 whatever the switch says
            factor = factor * (p.alpha / self.alpha) if self.alpha > 0 else np.zeros(p.n)
        return factor

    @staticmethod
    def _div_curl(ctx):
        p = ctx.particles
        return velocity_div_curl(p.pos, p.vel, p.mass, p.rho, ctx.grad_own, ctx.offsets, ctx.indices, ctx.periods)

    def record_switch_inputs(self, ctx, rates) -> None:
        """Set ``rates.div_v``, ``curl_v`` at the context's state for the alpha switch, as
        ``add`` does with ``ctx.record_switch`` (for rates evaluated without it)."""
        if self.alpha_switch is not None:
            rates.div_v, rates.curl_v = self._div_curl(ctx)

    def add(self, ctx, rates) -> None:
        p = ctx.particles
        cs = ctx.eos_state.sound_speed
        switch = self._factors(ctx, rates)
        viscosity_rates(p.pos, p.vel, p.mass, p.rho, cs, p.h, switch, ctx.grad_own, ctx.grad_nbr,
                        ctx.offsets, ctx.indices, ctx.periods,
                        self.alpha, self.beta, self.eps, rates.acc, rates.du, rates.max_mu)

    def add_jacobian(self, ctx, jac, dxdv: float) -> None:
        """Jacobian blocks; the switches, if on, are held at their current values."""
        p, k, s = ctx.particles, ctx.kernel, ctx.eos_state
        switch = self._factors(ctx)
        viscosity_jacobian(p.pos, p.vel, p.mass, p.rho, s.sound_speed, s.dc_drho, s.dc_du, p.h, switch,
                           ctx.offsets, ctx.indices, ctx.periods,
                           k.kind, k.sigma, self.alpha, self.beta, self.eps, dxdv,
                           jac.blocks, jac.diag_slot, jac.pair_slot)


@nb.njit(cache=True, parallel=True)
def viscosity_jacobian(pos, vel, mass, rho, cs, dc_drho, dc_du, h, switch, offsets, indices, periods,
                       kind, sigma, alpha, beta, eps, dxdv, blocks, diag_slot, pair_slot):
    """d(dv_i/dt, du_i/dt)/d(v, u, rho) of i and j for the Monaghan viscosity (switch held fixed).

    Chain rule through w = v_ij.r_ij, r^2, h_ij (via rho), c_ij (via EOS), rho_ij and G~_ij;
    derivatives with respect to the side-j unknowns go into block (i, j).
    """
    n, dim = pos.shape
    nvar = dim + 2
    iu = dim
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        dw = np.zeros((2, nvar))
        dr2 = np.zeros((2, nvar))
        dr = np.zeros((2, nvar))
        dhb = np.zeros((2, nvar))
        dcb = np.zeros((2, nvar))
        drb = np.zeros((2, nvar))
        dpi = np.zeros((2, nvar))
        dgb = np.zeros((2, nvar))
        di = diag_slot[i]
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            r = np.sqrt(r2)
            w = 0.0
            for a in range(dim):
                w += (vel[i, a] - vel[j, a]) * dx[a]
            g_i, gr_i, gh_i = kernel_gradient_derivs(kind, dim, sigma, r, h[i])
            g_j, gr_j, gh_j = kernel_gradient_derivs(kind, dim, sigma, r, h[j])
            gb = 0.5 * (g_i + g_j)
            if w >= 0.0 or gb == 0.0:
                continue
            hb = 0.5 * (h[i] + h[j])
            den = r2 + eps * hb * hb
            mu = hb * w / den
            cb = 0.5 * (cs[i] + cs[j])
            rb = 0.5 * (rho[i] + rho[j])
            sw = 0.5 * (switch[i] + switch[j])
            pij = sw * (-alpha * cb * mu + beta * mu * mu) / rb
            for side in range(2):
                sign = 1.0 if side == 0 else -1.0
                hk, rhok = (h[i], rho[i]) if side == 0 else (h[j], rho[j])
                dck_rho, dck_u = (dc_drho[i], dc_du[i]) if side == 0 else (dc_drho[j], dc_du[j])
                for b in range(dim):
                    dw[side, b] = sign * (dx[b] + dxdv * (vel[i, b] - vel[j, b]))
                    dr2[side, b] = sign * 2.0 * dxdv * dx[b]
                    dr[side, b] = sign * dxdv * dx[b] / r if r > 0 else 0.0
                dhb[side, ir] = -0.5 * hk / (dim * rhok)
                dcb[side, ir] = 0.5 * dck_rho
                dcb[side, iu] = 0.5 * dck_u
                drb[side, ir] = 0.5
            dgb[0, ir] = 0.5 * gh_i * (-h[i] / (dim * rho[i]))
            dgb[1, ir] = 0.5 * gh_j * (-h[j] / (dim * rho[j]))
            m = mass[j]
            for side in range(2):
                slot = di if side == 0 else pair_slot[e]
                for v in range(nvar):
                    if v < dim:
                        dgb[side, v] = 0.5 * (gr_i + gr_j) * dr[side, v]
                    dmu = (hb / den * dw[side, v] - hb * w / (den * den) * dr2[side, v]
                           + w * (den - 2.0 * eps * hb * hb) / (den * den) * dhb[side, v])
                    dpi[side, v] = (sw * (-alpha * cb + 2.0 * beta * mu) / rb * dmu
                                    - sw * alpha * mu / rb * dcb[side, v] - pij / rb * drb[side, v])
                    for a in range(dim):
                        ddx = 0.0
                        if v == a:
                            ddx = dxdv if side == 0 else -dxdv
                        blocks[slot, a, v] -= m * ((dpi[side, v] * gb + pij * dgb[side, v]) * dx[a] + pij * gb * ddx)
                    blocks[slot, iu, v] += 0.5 * m * ((dpi[side, v] * gb + pij * dgb[side, v]) * w
                                                      + pij * gb * dw[side, v])
