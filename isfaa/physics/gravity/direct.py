"""Direct-summation self-gravity, O(N^2), with kernel softening eps_ij = (eps_i + eps_j)/2.

3D: a_i = -G sum_j m_j M(q)/r^2 r^_ij;  2D (infinite cylinders, Green's function
2 G ln r): a_i = -2 G sum_j m_j M(q)/r r^_ij.  Pair terms are antisymmetric, so total
momentum is conserved to round-off.  E_pot = 1/2 sum_i m_i phi_i.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from ...kernels.kernel import Kernel
from ...neighbours.geometry import separation
from .pair_law import pair_force_derivatives, softened_pair
from .softening import softening_table
from .softening_terms import softening_sums, softening_z_jacobian
from ..terms.pressure import pressure_jacobian, pressure_omega_terms, pressure_rates
from .tidal import add_spherical_far_field, direct_tidal


@nb.njit(cache=True, parallel=True)
def direct_sum_at(targets, pos, mass, eps, periods, g_const, force_tab, pot_tab, pot_slope, q_max):
    """Accelerations and potentials at the particles ``targets`` due to all particles
    (direct summation; 2D: line masses, 3D: points)."""
    n, dim = pos.shape
    nt = targets.size
    acc = np.zeros((nt, dim))
    phi = np.zeros(nt)
    for t in nb.prange(nt):
        i = targets[t]
        dx = np.empty(dim)
        p_i = 0.0
        for j in range(n):
            if j == i:
                continue
            r2 = separation(pos, i, j, periods, dx)
            f, p = softened_pair(r2, 0.5 * (eps[i] + eps[j]), dim, force_tab, pot_tab, pot_slope, q_max)
            p_i += mass[j] * p
            for a in range(dim):
                acc[t, a] -= g_const * mass[j] * f * dx[a]
        phi[t] = g_const * p_i
    return acc, phi


def direct_sum(pos, mass, eps, periods, g_const, force_tab, pot_tab, pot_slope, q_max):
    """Accelerations and potentials of every particle by direct summation."""
    targets = np.arange(pos.shape[0], dtype=np.int64)
    return direct_sum_at(targets, pos, mass, eps, periods, g_const, force_tab, pot_tab, pot_slope, q_max)


@nb.njit(cache=True, parallel=True)
def near_field_jacobian(pos, mass, eps, deps_drho, offsets, indices, periods, g_const, force_tab, q_max,
                        dxdv, blocks, diag_slot, pair_slot, tidal_near, acc_near):
    """d a_i / d(v, rho) for the pairs of the neighbour list: a_i = -G sum_j m_j Phi(r, e_ij) r_ij,
    e_ij = (e_i + e_j)/2, gives d a_i/d r_ij = -G m_j [Phi I + Phi_r r_ij r_ij^T / r] and, inside
    the softening (q = r/e_ij < q_max), d a_i/d rho_k = -G m_j Phi_e (deps_drho_k / 2) r_ij for
    k = i, j, with Phi_e = dPhi/de = -(d Phi + r Phi_r)/e (Phi = F(q)/e^d up to a constant).
    ``deps_drho``: d e_k/d rho_k per particle (-h/(d rho) for adaptive softening e = h(rho),
    0 for a fixed length).  Also sets the list's share of each particle's tidal tensor,
    ``tidal_near``[i] = -G sum_j m_j [Phi I + Phi_r r_ij r_ij^T / r], and of its pull,
    ``acc_near``[i] (what ``add_spherical_far_field`` subtracts), from the same pair sums.
    Particle i's own block is summed in registers and stored once."""
    n, dim = pos.shape
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        tid = np.zeros((dim, dim))  # sum_j m_j [Phi I + Phi_r / r dx dx^T]
        pull = np.zeros(dim)        # sum_j m_j Phi dx
        own_rho = np.zeros(dim)     # d a_i / d rho_i, without G
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = separation(pos, i, j, periods, dx)
            r = np.sqrt(r2)
            ep = 0.5 * (eps[i] + eps[j])
            q = r / ep
            phi, phi_r = pair_force_derivatives(r, r2, ep, dim, force_tab, q_max)
            m = mass[j]
            c = g_const * m * dxdv
            cr = phi_r / r if r > 0 else 0.0
            sj = pair_slot[e]
            for a in range(dim):
                pull[a] += m * phi * dx[a]
                for b in range(dim):
                    t = (phi if a == b else 0.0) + cr * dx[a] * dx[b]
                    tid[a, b] += m * t
                    blocks[sj, a, b] += c * t
            if q < q_max:
                phi_e = -(dim * phi + r * phi_r) / ep
                ce = -0.5 * g_const * m * phi_e
                for a in range(dim):
                    own_rho[a] += ce * dx[a]
                    blocks[sj, a, ir] += ce * deps_drho[j] * dx[a]
        di = diag_slot[i]
        for a in range(dim):
            acc_near[i, a] = -g_const * pull[a]
            blocks[di, a, ir] += own_rho[a] * deps_drho[i]
            for b in range(dim):
                tidal_near[i, a, b] = -g_const * tid[a, b]
                blocks[di, a, b] -= g_const * dxdv * tid[a, b]


JACOBIANS = ("near", "spherical")  # gravity blocks of the Newton matrix (SoftenedGravity.add_jacobian)


@dataclass(frozen=True)
class SoftenedGravity(ABC):
    """What every gravity solver shares: the softening convention, ``add`` and the
    near-field Jacobian.  Subclasses provide ``accelerations(pos, mass, eps, periods)``.

    ``softening``: None = adaptive (eps_i = h_i, kernel-consistent), else a fixed length.
    ``grad_h_terms``: with adaptive softening and h following the evolved density, add the
    force that makes the energy of a changing softening conservative (``softening_terms.py``).
    ``jacobian``: the Newton matrix's gravity blocks, ``"near"`` (neighbour-list pairs) or
    ``"spherical"`` (also a spherical far field on each particle's own block).
    """

    kernel: Kernel
    g_const: float = 1.0
    softening: float | None = None
    jacobian: str = field(default="near", kw_only=True)
    grad_h_terms: bool = field(default=True, kw_only=True)

    def __post_init__(self) -> None:
        softening_table(self.kernel)  # validates the dimension, builds the table once
        if self.jacobian not in JACOBIANS:
            raise ValueError(f"unknown gravity Jacobian {self.jacobian!r}; allowed: "
                             f"{', '.join(repr(j) for j in JACOBIANS)}")

    @abstractmethod
    def accelerations(self, pos, mass, eps, periods):
        """(acc, phi) of every particle for softening lengths ``eps``."""

    @abstractmethod
    def tidal_tensors(self, ctx, eps) -> np.ndarray:
        """d a_i / d x_i (n, dim, dim) with every other particle fixed (``tidal.py``)."""

    def softening_lengths(self, p) -> np.ndarray:
        """eps_i per particle: h_i (adaptive) or the fixed length."""
        return p.h if self.softening is None else np.full(p.n, self.softening)

    def add(self, ctx, rates) -> None:
        """Add the accelerations and set the potential; with ``ctx.gravity_plan`` (a walk
        frozen over an implicit step, ``TreeGravity.freeze``) from that plan."""
        acc, phi = self._pull(ctx, self.softening_lengths(ctx.particles))
        rates.acc += acc
        rates.potential[:] = phi
        ctx.gravity_acc = acc
        if self._softening_moves(ctx):
            p = ctx.particles
            pressure_rates(p.pos, p.vel, p.mass, p.rho, self._pseudo_pressure(ctx), ctx.omega, ctx.grad_own,
                           ctx.grad_nbr, ctx.offsets, ctx.indices, ctx.periods, rates.acc, rates.du, False)

    def _softening_moves(self, ctx) -> bool:
        """Whether the grad-h terms of the softening apply: adaptive softening, h = h(rho) of
        an evolved density, a pair list."""
        return (self.grad_h_terms and self.softening is None and getattr(ctx, "h_from_rho", False)
                and getattr(ctx, "grad_own", None) is not None)

    def _pseudo_pressure(self, ctx, with_h_derivative: bool = False):
        """P_zeta = zeta rho^2 / 2 = -h rho Z / (2 d) per particle (``softening_terms.py``);
        with ``with_h_derivative`` the pair (P_zeta, dZ/dh) for the Jacobian."""
        p, tab = ctx.particles, softening_table(self.kernel)
        z, dz_dh = np.empty(p.n), np.empty(p.n if with_h_derivative else 0)
        softening_sums(p.pos, p.mass, p.h, ctx.offsets, ctx.indices, ctx.periods, self.g_const,
                       tab.potential_eps_derivative, tab.potential_eps_derivative_slope, tab.q_max, z, dz_dh)
        pz = -p.h * p.rho * z / (2.0 * p.dim)
        return (pz, dz_dh) if with_h_derivative else pz

    def _pull(self, ctx, eps):
        p = ctx.particles
        plan = getattr(ctx, "gravity_plan", None)
        if plan is not None and plan.n == p.n:
            return self.frozen_accelerations(plan, p.pos, p.mass, eps)
        return self.accelerations(p.pos, p.mass, eps, ctx.periods)

    def add_jacobian(self, ctx, jac, dxdv: float) -> None:
        """Blocks of the pairs of the neighbour list, including the softening's dependence on
        rho where e = h(rho) (``ctx.h_from_rho``); with ``jacobian="spherical"`` also each
        particle's own block of the far field (everything outside its list) as that of a
        spherical mass distribution about the centre of mass (``tidal.py``: without it, the
        rotations of a star's shells are growing modes of the matrix).  The far pair blocks
        are left to the residual (inexact Newton) or to the Newton-Krylov solver."""
        p = ctx.particles
        tab = softening_table(self.kernel)
        eps = self.softening_lengths(p)
        if self.softening is None and ctx.h_from_rho:
            deps_drho = -p.h / (p.dim * p.rho)
        else:
            deps_drho = np.zeros(p.n)
        tidal_near, acc_near = np.empty((p.n, p.dim, p.dim)), np.empty((p.n, p.dim))
        near_field_jacobian(p.pos, p.mass, eps, deps_drho, ctx.offsets, ctx.indices,
                            ctx.periods, self.g_const, tab.force, tab.q_max, dxdv, jac.blocks,
                            jac.diag_slot, jac.pair_slot, tidal_near, acc_near)
        if self.jacobian == "spherical":
            if np.any(np.asarray(ctx.periods) != 0.0):
                raise ValueError("gravity_jacobian 'spherical' needs open boundaries (a star), not periodic axes")
            tidal_far = self.tidal_tensors(ctx, eps) - tidal_near
            pull = ctx.gravity_acc if getattr(ctx, "gravity_acc", None) is not None else self._pull(ctx, eps)[0]
            centre = np.average(p.pos, axis=0, weights=p.mass)
            add_spherical_far_field(p.pos, centre, tidal_far, pull - acc_near, dxdv, jac.blocks, jac.diag_slot)
        if self._softening_moves(ctx):
            self._add_softening_terms_jacobian(ctx, jac, dxdv)

    def _add_softening_terms_jacobian(self, ctx, jac, dxdv: float) -> None:
        """The pseudo-pressure force's blocks: through the pressure term's loops at fixed Z
        (dP_zeta/drho = (1 - 1/d) P_zeta/rho, h rho ~ rho^(1 - 1/d)) with its Omega chain
        rule, and Z's own dependence on the positions and on h (``softening_z_jacobian``)."""
        p, k = ctx.particles, ctx.kernel
        pz, dz_dh = self._pseudo_pressure(ctx, with_h_derivative=True)
        tab = softening_table(self.kernel)
        softening_z_jacobian(p.pos, p.mass, p.rho, p.h, ctx.omega, ctx.grad_own, ctx.grad_nbr, ctx.offsets,
                             ctx.indices, ctx.periods, self.g_const, tab.potential_eps_derivative,
                             tab.potential_eps_derivative_slope, tab.q_max, dz_dh, dxdv, jac.blocks,
                             jac.diag_slot, jac.pair_slot)
        pressure_jacobian(p.pos, p.vel, p.mass, p.rho, p.h, ctx.omega, pz, (1.0 - 1.0 / p.dim) * pz / p.rho,
                          np.zeros(p.n), ctx.offsets, ctx.indices, ctx.periods, k.kind, k.sigma, dxdv,
                          jac.blocks, jac.diag_slot, jac.pair_slot, False)
        if ctx.omega_derivs is not None:
            pressure_omega_terms(p.pos, p.vel, p.mass, p.rho, p.h, pz, ctx.omega, ctx.grad_own, ctx.grad_nbr,
                                 ctx.omega_derivs[0], ctx.offsets, ctx.indices, ctx.periods, k.kind, k.sigma, dxdv,
                                 ctx.omega_coef, jac.blocks, jac.diag_slot, jac.pair_slot, False)


@dataclass(frozen=True)
class DirectGravity(SoftenedGravity):
    """Softened Newtonian gravity by direct summation (3D), or of infinite lines (2D).

    ``softening``: None = adaptive (eps_i = h_i, kernel-consistent), else a fixed length.
    Periodic axes use the nearest image only (no Ewald sum).
    """

    name: str = "gravity"

    def accelerations(self, pos, mass, eps, periods):
        """(acc, phi) of every particle: O(N^2) pairs."""
        tab = softening_table(self.kernel)
        return direct_sum(pos, mass, eps, periods, self.g_const, tab.force, tab.potential,
                          tab.potential_slope, tab.q_max)

    def tidal_tensors(self, ctx, eps) -> np.ndarray:
        """d a_i / d x_i over every pair, O(N^2)."""
        p, tab = ctx.particles, softening_table(self.kernel)
        return direct_tidal(p.pos, p.mass, eps, ctx.periods, self.g_const, tab.force, tab.q_max)

    def accelerations_at(self, targets, pos, mass, eps, periods):
        """(acc, phi) at the particles ``targets`` only (reference values for a subsample)."""
        tab = softening_table(self.kernel)
        return direct_sum_at(np.asarray(targets, dtype=np.int64), pos, mass, eps, periods,
                             self.g_const, tab.force, tab.potential, tab.potential_slope, tab.q_max)
