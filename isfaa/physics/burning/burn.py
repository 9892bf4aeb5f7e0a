"""One step's burn per particle: backward Euler at the step's end (rho, T), and the
derivatives of its energy that the outer Newton needs.

For molar abundances Y0 at the step's start and the end state (rho, T), solve
    G(Y) = Y - Y0 - dt Ydot(Y, rho, T) = 0
by Newton with the exact dense Jacobian I - dt dYdot/dY (backward Euler: L-stable, so
steps far beyond the burning time damp the fast modes, the proton captures' ~1e-9 s,
instead of ringing).  The step's energy source, per gram,
    S = -N_A c^2 sum_k m_k (Y_k - Y0_k) - dt eps_nu(rho, T),
is exactly the binding energy released (so E_tot - E_nuc + E_nu is conserved to the outer
solver's tolerance), and by the implicit function theorem
    dY/dx = (I - dt dYdot/dY)^-1 dt dYdot/dx,  x = T, rho,
so dS/dT and dS/drho are exact at the converged Y.  Neutrino losses (``neutrinos.py``)
take the step's starting abar and zbar.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .neutrinos import neutrino_loss
from .rates import rhs

MAX_ITERATIONS = 40
TOLERANCE = 1e-12  # max |dX| of a Newton update (mass fraction), a converged burn


@nb.njit(cache=True, parallel=True)
def burn_particles(rho, temp, y0, dt, abar, zbar, z, a, defect, reactants, stoich, prefactor, dens_exp,
                   set_start, sets, screen, pairs, code, with_neutrinos, y1, source, ds_dt, ds_drho, e_nu,
                   iterations):
    """Backward-Euler burn of every particle (module docstring) into ``y1`` (n, ns), the
    energy source ``source`` (erg/g over the step) with its ``ds_dt``, ``ds_drho``, the
    neutrino energy ``e_nu`` (erg/g) and Newton's ``iterations`` (-1: no convergence)."""
    n, ns = y0.shape
    npairs = pairs.shape[0]
    for i in nb.prange(n):
        y = y0[i].copy()
        ydot = np.zeros(ns)
        jyy = np.zeros((ns, ns))
        jt = np.zeros(ns)
        jr = np.zeros(ns)
        scr = np.zeros((npairs, 4))
        m = np.zeros((ns, ns))
        done = -1
        for it in range(MAX_ITERATIONS):
            rhs(rho[i], temp[i], y, z, a, reactants, stoich, prefactor, dens_exp, set_start, sets, screen, pairs,
                code, ydot, jyy, jt, jr, scr)
            for k in range(ns):
                for j in range(ns):
                    m[k, j] = -dt * jyy[k, j]
                m[k, k] += 1.0
            g = y - y0[i] - dt * ydot
            dy = np.linalg.solve(m, -g)
            change = 0.0
            for k in range(ns):
                y[k] += dy[k]
                change = max(change, abs(dy[k]) * a[k])
            if change < TOLERANCE:
                done = it + 1
                break
        iterations[i] = done
        rhs(rho[i], temp[i], y, z, a, reactants, stoich, prefactor, dens_exp, set_start, sets, screen, pairs,
            code, ydot, jyy, jt, jr, scr)
        for k in range(ns):
            for j in range(ns):
                m[k, j] = -dt * jyy[k, j]
            m[k, k] += 1.0
        dy_dt = np.linalg.solve(m, dt * jt)
        dy_drho = np.linalg.solve(m, dt * jr)
        s = 0.0
        st = 0.0
        sr = 0.0
        for k in range(ns):
            y1[i, k] = y[k]
            s -= defect[k] * (y[k] - y0[i, k])
            st -= defect[k] * dy_dt[k]
            sr -= defect[k] * dy_drho[k]
        enu = 0.0
        if with_neutrinos:
            snu, dsnu_dt, dsnu_drho = neutrino_loss(rho[i], temp[i], abar[i], zbar[i])
            enu = dt * snu
            s -= enu
            st -= dt * dsnu_dt
            sr -= dt * dsnu_drho
        source[i] = s
        ds_dt[i] = st
        ds_drho[i] = sr
        e_nu[i] = enu


@nb.njit(cache=True, parallel=True)
def heating_rates(rho, temp, y, abar, zbar, z, a, defect, reactants, stoich, prefactor, dens_exp, set_start,
                  sets, screen, pairs, code, with_neutrinos, eps_nuc, eps_nu):
    """Nuclear heating eps_nuc = -N_A c^2 sum_k m_k dY_k/dt and neutrino losses eps_nu
    (erg/g/s) of every particle at its state (what the step-size bound reads)."""
    n, ns = y.shape
    npairs = pairs.shape[0]
    for i in nb.prange(n):
        ydot = np.zeros(ns)
        jyy = np.zeros((ns, ns))
        jt = np.zeros(ns)
        jr = np.zeros(ns)
        scr = np.zeros((npairs, 4))
        rhs(rho[i], temp[i], y[i], z, a, reactants, stoich, prefactor, dens_exp, set_start, sets, screen, pairs,
            code, ydot, jyy, jt, jr, scr)
        e = 0.0
        for k in range(ns):
            e -= defect[k] * ydot[k]
        eps_nuc[i] = e
        eps_nu[i] = neutrino_loss(rho[i], temp[i], abar[i], zbar[i])[0] if with_neutrinos else 0.0
