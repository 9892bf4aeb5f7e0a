"""The softened pair law of every gravity solver, from the kernel's tables (``softening.py``):
force and potential factors of a pair (``softened_pair``) and the force factor's radial
derivative for the Jacobian (``pair_force_derivatives``)."""
from __future__ import annotations

import numba as nb
import numpy as np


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


@nb.njit(cache=True, inline="always")
def _slope(table, q, q_max):
    step = q_max / (table.size - 1)
    k = min(int(q / step), table.size - 2)
    return (table[k + 1] - table[k]) / step


@nb.njit(cache=True, inline="always")
def pair_force_derivatives(r, r2, ep, dim, force_tab, q_max):
    """(Phi, dPhi/dr) of the softened pair law a_i = -G m_j Phi(r) r_ij at separation r
    (r2 = r^2) and softening ep (3D: Phi = 1/r^3 beyond q_max ep; 2D: Phi = 2/r^2)."""
    q = r / ep
    if dim == 3:
        if q >= q_max:
            return 1.0 / (r2 * r), -3.0 / (r2 * r2)
        return _lookup(force_tab, q, q_max) / ep**3, _slope(force_tab, q, q_max) / ep**4
    if q >= q_max:
        return 2.0 / r2, -4.0 / (r2 * r)
    return 2.0 * _lookup(force_tab, q, q_max) / ep**2, 2.0 * _slope(force_tab, q, q_max) / ep**3
