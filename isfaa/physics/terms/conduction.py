"""Heat conduction (the first of the seed's requirements "not implemented yet", section 4.1),
du/dt = (1/rho) div(kappa grad T), in the SPH form of Brookshaw (1985, Proc. ASA 6, 207)
with the harmonic-mean conductivity of Cleary & Monaghan (1999, J. Comput. Phys. 148, 227):

    du_i/dt = sum_j m_j kappa_ij (T_i - T_j) Gbar_ij / (rho_i rho_j),
    kappa_ij = 4 kappa_i kappa_j / (kappa_i + kappa_j),
    Gbar_ij = [G(r_ij, h_i) / Omega_i + G(r_ij, h_j) / Omega_j] / 2,

G = (dW/dr)/r <= 0 (``pairs.gradient_factors``), so heat flows from hot to cold.  For equal
conductivities and Omega = 1 this is Brookshaw's Laplacian, lap T_i ~ 2 sum_j (m_j/rho_j)
(T_i - T_j) G_ij, times kappa/rho_i.  Its normalisation is the kernel's discrete second
moment -sum_j (m_j/rho_j) G_ij r_ij^2 / d, which is exactly the grad-h factor Omega_i
(Omega_i = 1 + h_i/(d rho_i) drho_i/dh_i; on a lattice 0.991 for the cubic spline in 2D,
0.946 for Wendland C2, at eta = 1.2), so dividing each side's G by its Omega, as Phantom's
dissipation terms do (Price et al. 2018, PASA 35, e031, eq. 40), makes the Laplacian exact
for quadratic fields on such a lattice (without it the heat diffuses 1-5 % slowly there,
whatever the resolution).  Each pair's two contributions m_i du_i and m_j du_j cancel: the
total energy is conserved to round-off.  Explicit stability (``timestep.diffusion_timestep``):
dt < C h^2 / D with the diffusivity D = kappa / (rho c_v), c_v = 1/(dT/du)_rho.

T and its derivatives come from the EOS state (``temperature``, ``dt_du``, ``dt_drho``), so
the term needs an EOS that defines a temperature (e.g. ``IdealGas(mean_molecular_weight=...)``,
the stellar EOS).  The conductivity model gives kappa(rho, T) and its two derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ...kernels.shapes import shape_df_over_q, shape_dg
from ..jacobian import kernel_gradient_derivs
from ...neighbours.geometry import separation


@dataclass(frozen=True)
class ConstantConductivity:
    """kappa (erg s^-1 cm^-1 K^-1 in CGS) the same everywhere."""

    kappa: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.kappa) and self.kappa > 0.0):
            raise ValueError(f"conductivity must be a finite number > 0, got {self.kappa!r}")

    def values(self, rho, temp):
        """(kappa, dkappa/drho, dkappa/dT) per particle."""
        n = np.shape(rho)
        return np.full(n, self.kappa), np.zeros(n), np.zeros(n)


@dataclass(frozen=True)
class PowerLawConductivity:
    """kappa = kappa_0 (rho / rho_ref)^a (T / T_ref)^b: e.g. a = 0, b = 5/2 for Spitzer's
    conduction by non-degenerate electrons; radiative diffusion, kappa = 16 sigma T^3 /
    (3 kappa_op rho), has a = -1, b = 3 at a constant opacity and a = -2, b = 13/2 with
    Kramers' kappa_op ~ rho T^-7/2."""

    kappa0: float
    rho_exponent: float = 0.0
    temperature_exponent: float = 0.0
    rho_ref: float = 1.0
    t_ref: float = 1.0

    def __post_init__(self) -> None:
        for name in ("kappa0", "rho_ref", "t_ref"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")

    def values(self, rho, temp):
        kappa = self.kappa0 * (np.asarray(rho) / self.rho_ref) ** self.rho_exponent * (
            np.asarray(temp) / self.t_ref) ** self.temperature_exponent
        return kappa, self.rho_exponent * kappa / rho, self.temperature_exponent * kappa / temp


def _temperature_of(state, what: str):
    if state is None or state.temperature is None or state.dt_du is None or state.dt_drho is None:
        raise ValueError(f"heat conduction needs an EOS with a temperature and its derivatives "
                         f"(dT/du, dT/drho) for {what}; e.g. an ideal gas with a mean molecular "
                         f"weight, or the stellar EOS")
    return state.temperature


@nb.njit(cache=True, inline="always")
def _pair_conductivity(ki, kj):
    """(kappa_ij, dkappa_ij/dkappa_i, dkappa_ij/dkappa_j) of the harmonic mean."""
    s = ki + kj
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    return 4.0 * ki * kj / s, 4.0 * kj * kj / (s * s), 4.0 * ki * ki / (s * s)


@nb.njit(cache=True, parallel=True)
def conduction_rate(mass, rho, temp, kappa, omega, grad_own, grad_nbr, offsets, indices, du):
    """Add du_i/dt = sum_j m_j kappa_ij (T_i - T_j) Gbar_ij / (rho_i rho_j) to ``du``."""
    n = rho.size
    for i in nb.prange(n):
        acc = 0.0
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            kij = _pair_conductivity(kappa[i], kappa[j])[0]
            gbar = 0.5 * (grad_own[e] / omega[i] + grad_nbr[e] / omega[j])
            acc += mass[j] * kij * (temp[i] - temp[j]) * gbar / rho[j]
        du[i] += acc / rho[i]


@nb.njit(cache=True, parallel=True)
def conduction_jacobian(pos, mass, rho, h, omega, temp, t_u, t_rho, kappa, k_rho, k_t, offsets, indices, periods,
                        kind, sigma, h_from_rho, dxdv, with_omega, dom_drho, coef, blocks, diag_slot, pair_slot):
    """d(du_i/dt)/d(v, u, rho) of particles i and j: through T_i, T_j (dT/du, dT/drho), the
    conductivities, 1/(rho_i rho_j), the kernel's r_ij (positions, times ``dxdv``) and, where
    h follows the density (``h_from_rho``), its h_i and h_j (dh/drho = -h/(d rho)) at fixed
    Omega.  ``with_omega`` (grad-h on): d(du_i/dt)/dOmega_i to ``coef`` (chained by
    ``add_omega_chain_rule``), and the dependence on Omega_j through rho_j and the pair's own
    share of the positions, as the pressure term's (``pressure_omega_terms``; Omega_j's
    second ring left out)."""
    n, dim = pos.shape
    iu = dim
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        own = np.zeros(dim + 2)  # row u of particle i's own block, summed in registers
        d_omega_i = 0.0
        dki = k_rho[i] + k_t[i] * t_rho[i]  # dkappa_i/drho_i at fixed u
        dh_i = -h[i] / (dim * rho[i]) if h_from_rho else 0.0
        inv_om_i = 1.0 / omega[i]
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            gi, gi_r, gi_h = kernel_gradient_derivs(kind, dim, sigma, r, h[i])
            gj, gj_r, gj_h = kernel_gradient_derivs(kind, dim, sigma, r, h[j])
            inv_om_j = 1.0 / omega[j]
            gi, gi_r, gi_h = gi * inv_om_i, gi_r * inv_om_i, gi_h * inv_om_i
            gj, gj_r, gj_h = gj * inv_om_j, gj_r * inv_om_j, gj_h * inv_om_j
            gbar = 0.5 * (gi + gj)
            if gbar == 0.0 and gi_r == 0.0 and gj_r == 0.0:
                continue
            kij, dk_i, dk_j = _pair_conductivity(kappa[i], kappa[j])
            c = mass[j] / (rho[i] * rho[j])
            diff = temp[i] - temp[j]
            f = c * kij * diff * gbar  # this pair's share of du_i/dt
            base = c * diff * gbar  # d f / d kappa_ij
            sj = pair_slot[e]
            own[iu] += c * kij * gbar * t_u[i] + base * dk_i * k_t[i] * t_u[i]
            blocks[sj, iu, iu] += -c * kij * gbar * t_u[j] + base * dk_j * k_t[j] * t_u[j]
            own[ir] += c * kij * gbar * t_rho[i] - f / rho[i] + base * dk_i * dki
            dh_j = -h[j] / (dim * rho[j]) if h_from_rho else 0.0
            own[ir] += c * kij * diff * 0.5 * gi_h * dh_i
            blocks[sj, iu, ir] += (-c * kij * gbar * t_rho[j] - f / rho[j]
                                   + base * dk_j * (k_rho[j] + k_t[j] * t_rho[j])
                                   + c * kij * diff * 0.5 * gj_h * dh_j)
            if r > 0.0:
                dgdr = c * kij * diff * 0.5 * (gi_r + gj_r) / r
                for b in range(dim):
                    d = dgdr * dx[b] * dxdv
                    own[b] += d
                    blocks[sj, iu, b] -= d
            if with_omega:
                d_omega_i -= c * kij * diff * 0.5 * gi * inv_om_i
                r_ij = -c * kij * diff * 0.5 * gj * inv_om_j  # d f_i / d Omega_j
                blocks[sj, iu, ir] += r_ij * dom_drho[j]
                if r > 0.0:
                    hj = h[j]
                    qj = r / hj
                    big_fp = (dim + 2) * qj * shape_df_over_q(kind, dim, qj) + qj * qj * shape_dg(kind, dim, qj)
                    kj = -hj / (dim * rho[j]) * mass[i] * sigma / hj ** (dim + 2) * big_fp / r  # dOmega_j/dr_i / dx
                    for b in range(dim):
                        t = r_ij * kj * dx[b] * dxdv
                        own[b] += t
                        blocks[sj, iu, b] -= t
        di = diag_slot[i]
        for b in range(dim + 2):
            blocks[di, iu, b] += own[b]
        if with_omega:
            coef[i, iu] += d_omega_i


@dataclass(frozen=True)
class HeatConduction:
    """Heat conduction with a conductivity model (``ConstantConductivity``,
    ``PowerLawConductivity``: anything with ``values(rho, T) -> (kappa, dkappa/drho, dkappa/dT)``)."""

    conductivity: object
    name: str = "conduction"
    needs_eos: bool = True

    def _kappa(self, ctx):
        s = ctx.eos_state
        temp = _temperature_of(s, "its rates")
        return temp, self.conductivity.values(ctx.particles.rho, temp)

    def add(self, ctx, rates) -> None:
        p = ctx.particles
        temp, (kappa, _, _) = self._kappa(ctx)
        conduction_rate(p.mass, p.rho, temp, kappa, ctx.omega, ctx.grad_own, ctx.grad_nbr, ctx.offsets, ctx.indices,
                        rates.du)
        d = kappa * ctx.eos_state.dt_du / p.rho  # D = kappa / (rho c_v), for the explicit time step
        rates.diffusivity = d if rates.diffusivity is None else np.maximum(rates.diffusivity, d)

    def add_jacobian(self, ctx, jac, dxdv: float) -> None:
        p, k, s = ctx.particles, ctx.kernel, ctx.eos_state
        temp, (kappa, k_rho, k_t) = self._kappa(ctx)
        with_omega = ctx.omega_derivs is not None
        dom_drho = ctx.omega_derivs[0] if with_omega else np.zeros(0)
        coef = ctx.omega_coef if with_omega else np.zeros((0, p.dim + 2))
        conduction_jacobian(p.pos, p.mass, p.rho, p.h, ctx.omega, temp, s.dt_du, s.dt_drho, kappa, k_rho, k_t,
                            ctx.offsets, ctx.indices, ctx.periods, k.kind, k.sigma, ctx.h_from_rho, dxdv,
                            with_omega, dom_drho, coef, jac.blocks, jac.diag_slot, jac.pair_slot)
