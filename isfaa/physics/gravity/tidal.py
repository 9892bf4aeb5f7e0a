"""The far field's share of each particle's own block in the implicit Newton matrix.

The sparse Jacobian holds gravity's blocks for the pairs of the SPH neighbour list only
(``direct.near_field_jacobian``).  What it misses matters at long steps: a rigid rotation
dx_i = w x (x_i - c) turns every pull with it, d a_i = w x a_i, but in a star the near field
carries almost none of the pull (0.999 of it is far, in the lattice ball of the tests), while
the pressure blocks turn the whole pressure force, which balances the whole pull.  So the
rotations of a star's shells are growing modes of the near-field matrix, with rate
lambda = theta dt g^far / r, and the Newton matrix I - theta dt D has eigenvalues
1 - (theta dt)^2 g^far / r for them.  Measured on the relaxed 1e4-particle white dwarf (quiet
model, t = 7.5 s, a 0.375 s step): the three largest real eigenvalues of the near-field D,
3.22-3.24 /s, are tangential flows of the inner 0.06-0.47 R (no radial part), on which the
exact (finite-difference) Jacobian has Rayleigh quotients of -0.24 /s; they would make the
matrix singular at dt ~ 0.48 s.

``add_spherical_far_field`` adds, on particle i's own block, the far field of a spherical mass
distribution about the centre of mass: across r, -(g_i^far / r_i) (I - n n^T), which turns
w x a_i^far with any rotation about the centre; along r, n^T T_i^far n, particle i moving
through the far field held still.  T_i^far and a_i^far are the tidal tensor and the pull of
everything outside i's list:
    T_i = -G sum_j m_j [Phi I + (Phi_r / r) r_ij r_ij^T]   (Phi = 1/r^3 for point masses)
by the step's frozen tree walk (``tree_plan``: monopoles of accepted nodes, the softened pair
law for opened leaves) or direct summation, less the neighbour pairs (their sums come from
``direct.near_field_jacobian``).  On those rotation modes the Rayleigh quotients become
-0.53 /s (the tidal tensor alone, without the spherical tangential part, gives 2.66 /s: most
of the far pull comes from mass the tensor cancels).
It is a Newton-matrix approximation only: the residual, and so the solution, is unchanged.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ...neighbours.geometry import separation
from .pair_law import pair_force_derivatives
from .tree_plan import gather_group
from .tree_walk import N_CHUNKS


@nb.njit(cache=True, inline="always")
def _add_pair_tidal(out, i, dx, r2, m, ep, dim, force_tab, q_max):
    """out[i] += -m [Phi I + Phi_r / r dx dx^T] (the factor G is applied by the caller)."""
    r = np.sqrt(r2)
    phi, phi_r = pair_force_derivatives(r, r2, ep, dim, force_tab, q_max)
    cr = phi_r / r
    for a in range(dim):
        for b in range(dim):
            out[i, a, b] -= m * ((phi if a == b else 0.0) + cr * dx[a] * dx[b])


@nb.njit(cache=True, parallel=True)
def direct_tidal(pos, mass, eps, periods, g_const, force_tab, q_max):
    """T_i over every pair (direct summation, nearest image), O(N^2)."""
    n, dim = pos.shape
    out = np.zeros((n, dim, dim))
    for i in nb.prange(n):
        dx = np.empty(dim)
        for j in range(n):
            if j == i:
                continue
            r2 = separation(pos, i, j, periods, dx)
            if r2 > 0.0:
                _add_pair_tidal(out, i, dx, r2, mass[j], 0.5 * (eps[i] + eps[j]), dim, force_tab, q_max)
    return out * g_const


@nb.njit(cache=True, parallel=True)
def frozen_tidal(pos, mass, eps, order, nodes, start, end, groups, offsets, node, kind, g_const, force_tab, q_max):
    """T_i from a frozen tree walk (sorted inputs as ``tree_plan.frozen_walk``; result in the
    original order): monopole of each accepted node, the softened pair law for opened leaves.
    Each group's interactions are gathered into contiguous lists (``gather_group``) and
    summed per target by ``_tidal_group`` (vectorised loops)."""
    n = pos.shape[0]
    out = np.zeros((n, 3, 3))
    n_groups = groups.size - 1
    n_chunks = min(N_CHUNKS, n_groups)
    for chunk in nb.prange(n_chunks):
        ml = np.empty((10, nodes.shape[0]))
        nl = np.empty((5, n))
        nidx = np.empty(n, np.int64)
        flag = np.empty(n, np.bool_)
        for g in range(chunk * n_groups // n_chunks, (chunk + 1) * n_groups // n_chunks):
            n_m, n_n = gather_group(g, pos, mass, eps, nodes, start, end, offsets, node, kind, ml, nl, nidx)
            _tidal_group(groups[g], groups[g + 1], pos, eps, order, g_const, force_tab, q_max, ml, n_m, nl, nidx,
                         n_n, flag, out)
    return out


@nb.njit(cache=True, inline="always")
def _tidal_terms(mphi, mcr, dx, dy, dz):
    """The six components (xx, xy, xz, yy, yz, zz) of m [Phi I + (Phi_r / r) dx dx^T], given
    m Phi and m Phi_r / r."""
    return (mphi + mcr * dx * dx, mcr * dx * dy, mcr * dx * dz,
            mphi + mcr * dy * dy, mcr * dy * dz, mphi + mcr * dz * dz)


@nb.njit(cache=True, fastmath=True, error_model="numpy")  # no division checks: vectorises
def _tidal_group(g0, g1, pos, eps, order, g_const, force_tab, q_max, ml, n_m, nl, nidx, n_n, flag, out):
    """T_t = -G sum_j m_j [Phi I + (Phi_r / r) r r^T] of the targets g0..g1-1 over ``n_m``
    monopoles and ``n_n`` leaf particles (Phi = 1/r^3, Phi_r / r = -3/r^5 beyond q_max eps_tj;
    the softened law ``pair_force_derivatives`` within, and not for t itself); the six
    components (``_tidal_terms``) summed in registers, stored once (symmetric by construction)."""
    for t in range(g0, g1):
        xt, yt, zt, et = pos[t, 0], pos[t, 1], pos[t, 2], eps[t]
        txx = txy = txz = tyy = tyz = tzz = 0.0
        for m in range(n_m):  # monopoles of the accepted nodes
            dx = xt - ml[0, m]
            dy = yt - ml[1, m]
            dz = zt - ml[2, m]
            rinv2 = 1.0 / (dx * dx + dy * dy + dz * dz)
            mphi = ml[3, m] * rinv2 * np.sqrt(rinv2)
            mcr = -3.0 * mphi * rinv2
            axx, axy, axz, ayy, ayz, azz = _tidal_terms(mphi, mcr, dx, dy, dz)
            txx, txy, txz = txx - axx, txy - axy, txz - axz
            tyy, tyz, tzz = tyy - ayy, tyz - ayz, tzz - azz
        for m in range(n_n):  # leaf particles beyond the softening: point masses (vectorised)
            dx = xt - nl[0, m]
            dy = yt - nl[1, m]
            dz = zt - nl[2, m]
            r2 = dx * dx + dy * dy + dz * dz
            reach = 0.5 * q_max * (et + nl[4, m])
            newton = r2 >= reach * reach
            flag[m] = not newton  # the rest (and t itself) go through the softened law below
            rinv2 = 1.0 / (r2 if newton else 1.0)
            mphi = (nl[3, m] if newton else 0.0) * rinv2 * np.sqrt(rinv2)
            mcr = -3.0 * mphi * rinv2
            axx, axy, axz, ayy, ayz, azz = _tidal_terms(mphi, mcr, dx, dy, dz)
            txx, txy, txz = txx - axx, txy - axy, txz - axz
            tyy, tyz, tzz = tyy - ayy, tyz - ayz, tzz - azz
        for m in range(n_n):  # softened pairs
            if not flag[m] or nidx[m] == t:
                continue
            dx = xt - nl[0, m]
            dy = yt - nl[1, m]
            dz = zt - nl[2, m]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 > 0.0:
                r = np.sqrt(r2)
                phi, phi_r = pair_force_derivatives(r, r2, 0.5 * (et + nl[4, m]), 3, force_tab, q_max)
                mj = nl[3, m]
                axx, axy, axz, ayy, ayz, azz = _tidal_terms(mj * phi, mj * phi_r / r, dx, dy, dz)
                txx, txy, txz = txx - axx, txy - axy, txz - axz
                tyy, tyz, tzz = tyy - ayy, tyz - ayz, tzz - azz
        i = order[t]
        out[i, 0, 0] = g_const * txx
        out[i, 0, 1] = out[i, 1, 0] = g_const * txy
        out[i, 0, 2] = out[i, 2, 0] = g_const * txz
        out[i, 1, 1] = g_const * tyy
        out[i, 1, 2] = out[i, 2, 1] = g_const * tyz
        out[i, 2, 2] = g_const * tzz


@nb.njit(cache=True, parallel=True)
def add_spherical_far_field(pos, centre, tidal_far, acc_far, dxdv, blocks, diag_slot):
    """d a_i / d v_i += dxdv C_i, C_i = (n^T T_i^far n) n n^T - (g_i^far / r_i) (I - n n^T),
    n = (x_i - centre) / r_i, g^far = -a^far . n: the far field of a spherical mass
    distribution about ``centre`` that turns with any rotation about it (tangential part) and
    holds still while particle i moves radially through it (radial part)."""
    n_part, dim = pos.shape
    for i in nb.prange(n_part):
        nrm = np.empty(dim)
        r2 = 0.0
        for a in range(dim):
            nrm[a] = pos[i, a] - centre[a]
            r2 += nrm[a] * nrm[a]
        if r2 == 0.0:
            continue
        r = np.sqrt(r2)
        for a in range(dim):
            nrm[a] /= r
        radial = 0.0
        g_far = 0.0
        for a in range(dim):
            g_far -= acc_far[i, a] * nrm[a]
            for b in range(dim):
                radial += nrm[a] * tidal_far[i, a, b] * nrm[b]
        tangential = -g_far / r
        d = diag_slot[i]
        for a in range(dim):
            for b in range(dim):
                nn = nrm[a] * nrm[b]
                blocks[d, a, b] += dxdv * (radial * nn + tangential * ((1.0 if a == b else 0.0) - nn))
