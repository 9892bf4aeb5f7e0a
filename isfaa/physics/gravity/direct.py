"""Direct-summation self-gravity, O(N^2), with kernel softening eps_ij = (eps_i + eps_j)/2.

3D: a_i = -G sum_j m_j M(q)/r^2 r^_ij;  2D (infinite cylinders, Green's function
2 G ln r): a_i = -2 G sum_j m_j M(q)/r r^_ij.  Pair terms are antisymmetric, so total
momentum is conserved to round-off.  E_pot = 1/2 sum_i m_i phi_i.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numba as nb
import numpy as np

from ...kernels.kernel import Kernel
from ...neighbours.geometry import min_image
from .softening import softening_table


@nb.njit(cache=True, inline="always")
def _lookup(table, q, q_max):
    x = q / q_max * (table.size - 1)
    k = min(int(x), table.size - 2)
    t = x - k
    return table[k] * (1.0 - t) + table[k + 1] * t


@nb.njit(cache=True, inline="always")
def _lookup_hermite(table, slope, q, q_max):
    step = q_max / (table.size - 1)
    x = q / step
    k = min(int(x), table.size - 2)
    t = x - k
    t2 = t * t
    t3 = t2 * t
    return ((2 * t3 - 3 * t2 + 1) * table[k] + (t3 - 2 * t2 + t) * step * slope[k]
            + (-2 * t3 + 3 * t2) * table[k + 1] + (t3 - t2) * step * slope[k + 1])


@nb.njit(cache=True, inline="always")
def softened_pair(r2, e, dim, force_tab, pot_tab, pot_slope, q_max):
    """Softened pair factors ``(f, p)`` at squared separation ``r2`` and softening ``e``:
    a_i -= G m_j f dx_ij and phi_i += G m_j p.  3D: f = 1/r^3, p = -1/r for q = r/e >= q_max,
    else f = [M(q)/q^3]/e^3, p = -Phi(q)/e.  2D: f = 2/r^2, p = 2 ln r, else
    f = 2 [M(q)/q^2]/e^2, p = 2 (ln e + Psi(q)).  Shared by every gravity solver."""
    r = np.sqrt(r2)
    q = r / e
    if dim == 3:
        if q >= q_max:
            return 1.0 / (r2 * r), -1.0 / r
        return (_lookup(force_tab, q, q_max) / (e * e * e),
                -_lookup_hermite(pot_tab, pot_slope, q, q_max) / e)
    if q >= q_max:
        return 2.0 / r2, 2.0 * np.log(r)
    return (2.0 * _lookup(force_tab, q, q_max) / (e * e),
            2.0 * (np.log(e) + _lookup_hermite(pot_tab, pot_slope, q, q_max)))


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
            r2 = 0.0
            for a in range(dim):
                dx[a] = min_image(pos[i, a] - pos[j, a], periods[a])
                r2 += dx[a] * dx[a]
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


@nb.njit(cache=True, inline="always")
def _slope(table, q, q_max):
    step = q_max / (table.size - 1)
    k = min(int(q / step), table.size - 2)
    return (table[k + 1] - table[k]) / step


@nb.njit(cache=True, parallel=True)
def near_field_jacobian(pos, mass, eps, deps_drho, offsets, indices, periods, g_const, force_tab, q_max,
                        dxdv, blocks, diag_slot, pair_slot):
    """d a_i / d(v, rho) for the pairs of the neighbour list: a_i = -G sum_j m_j Phi(r, e_ij) r_ij,
    e_ij = (e_i + e_j)/2, gives d a_i/d r_ij = -G m_j [Phi I + Phi_r r_ij r_ij^T / r] and, inside
    the softening (q = r/e_ij < q_max), d a_i/d rho_k = -G m_j Phi_e (deps_drho_k / 2) r_ij for
    k = i, j, with Phi_e = dPhi/de = -(d Phi + r Phi_r)/e (Phi = F(q)/e^d up to a constant).
    ``deps_drho``: d e_k/d rho_k per particle (-h/(d rho) for adaptive softening e = h(rho),
    0 for a fixed length)."""
    n, dim = pos.shape
    ir = dim + 1
    for i in nb.prange(n):
        dx = np.empty(dim)
        di = diag_slot[i]
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r2 = 0.0
            for a in range(dim):
                dx[a] = min_image(pos[i, a] - pos[j, a], periods[a])
                r2 += dx[a] * dx[a]
            r = np.sqrt(r2)
            ep = 0.5 * (eps[i] + eps[j])
            q = r / ep
            if dim == 3:
                if q >= q_max:
                    phi, phi_r = 1.0 / (r2 * r), -3.0 / (r2 * r2)
                else:
                    phi = _lookup(force_tab, q, q_max) / ep**3
                    phi_r = _slope(force_tab, q, q_max) / ep**4
            else:
                if q >= q_max:
                    phi, phi_r = 2.0 / r2, -4.0 / (r2 * r)
                else:
                    phi = 2.0 * _lookup(force_tab, q, q_max) / ep**2
                    phi_r = 2.0 * _slope(force_tab, q, q_max) / ep**3
            c = g_const * mass[j] * dxdv
            cr = phi_r / r if r > 0 else 0.0
            sj = pair_slot[e]
            for a in range(dim):
                for b in range(dim):
                    d = c * ((phi if a == b else 0.0) + cr * dx[a] * dx[b])
                    blocks[di, a, b] -= d
                    blocks[sj, a, b] += d
            if q < q_max:
                phi_e = -(dim * phi + r * phi_r) / ep
                ce = -0.5 * g_const * mass[j] * phi_e
                for a in range(dim):
                    blocks[di, a, ir] += ce * deps_drho[i] * dx[a]
                    blocks[sj, a, ir] += ce * deps_drho[j] * dx[a]


@dataclass(frozen=True)
class SoftenedGravity(ABC):
    """What every gravity solver shares: the softening convention, ``add`` and the
    near-field Jacobian.  Subclasses provide ``accelerations(pos, mass, eps, periods)``.

    ``softening``: None = adaptive (eps_i = h_i, kernel-consistent), else a fixed length.
    """

    kernel: Kernel
    g_const: float = 1.0
    softening: float | None = None

    def __post_init__(self) -> None:
        softening_table(self.kernel)  # validates the dimension, builds the table once

    @abstractmethod
    def accelerations(self, pos, mass, eps, periods):
        """(acc, phi) of every particle for softening lengths ``eps``."""

    def softening_lengths(self, p) -> np.ndarray:
        """eps_i per particle: h_i (adaptive) or the fixed length."""
        return p.h if self.softening is None else np.full(p.n, self.softening)

    def add(self, ctx, rates) -> None:
        """Add the accelerations and set the potential; with ``ctx.gravity_plan`` (a walk
        frozen over an implicit step, ``TreeGravity.freeze``) from that plan."""
        p = ctx.particles
        plan = getattr(ctx, "gravity_plan", None)
        if plan is not None and plan.n == p.n:
            acc, phi = self.frozen_accelerations(plan, p.pos, p.mass, self.softening_lengths(p))
        else:
            acc, phi = self.accelerations(p.pos, p.mass, self.softening_lengths(p), ctx.periods)
        rates.acc += acc
        rates.potential[:] = phi

    def add_jacobian(self, ctx, jac, dxdv: float) -> None:
        """Near-field blocks only (pairs inside the kernel support), including the softening's
        dependence on rho where e = h(rho) (``ctx.h_from_rho``); the far field is left to
        the residual (inexact Newton) or to the Newton-Krylov solver."""
        p = ctx.particles
        tab = softening_table(self.kernel)
        if self.softening is None and ctx.h_from_rho:
            deps_drho = -p.h / (p.dim * p.rho)
        else:
            deps_drho = np.zeros(p.n)
        near_field_jacobian(p.pos, p.mass, self.softening_lengths(p), deps_drho, ctx.offsets, ctx.indices,
                            ctx.periods, self.g_const, tab.force, tab.q_max, dxdv, jac.blocks,
                            jac.diag_slot, jac.pair_slot)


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

    def accelerations_at(self, targets, pos, mass, eps, periods):
        """(acc, phi) at the particles ``targets`` only (reference values for a subsample)."""
        tab = softening_table(self.kernel)
        return direct_sum_at(np.asarray(targets, dtype=np.int64), pos, mass, eps, periods,
                             self.g_const, tab.force, tab.potential, tab.potential_slope, tab.q_max)
