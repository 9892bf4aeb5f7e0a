"""One step's burn per particle by the theta-method between the step's start (rho0, T0)
and end (rho, T), and the derivatives of its energy that the outer Newton needs.

For molar abundances Y0 at the start, solve, with a weight theta_r per reaction r,
    G(Y) = Y - Y0 - dt sum_r stoich_r [theta_r R_r(Y, rho, T) + (1 - theta_r) R_r(Y0, rho0, T0)] = 0
by Newton with the exact dense Jacobian.  Weights per reaction keep every reaction's
stoichiometry (baryons, charge, and so the energy, are conserved by each).  Reactions of
the heavy nuclei (12C+12C, 12C+16O, ...) take theta = 1/2, trapezoidal, second order in the
runaway's temperature history (backward Euler takes the rates at the step's end, ~20 x
dlnT too fast a step for rates ~ T^20: 21 % early at dlnT = 1.4 % a step); the captures of
the light particles p and 4He (lifetimes 1e-9-1e-3 s) take theta = 1, backward Euler,
L-stable: their trapezoidal half step from the start would consume more than there is
(Y_p < 0 at any dt >> 1e-9 s), while backward Euler captures what the step produces.
With per-species weights instead (p alone backward Euler) the runaway time was first
order, -0.92 % at dlnT = 0.5 %: the protons' production then follows the end state.
The step's energy source, per gram,
    S = -N_A c^2 sum_k m_k (Y_k - Y0_k) - dt [theta eps_nu(rho, T) + (1 - theta) eps_nu(rho0, T0)],
is exactly the binding energy released (so E_tot - E_nuc + E_nu is conserved to the outer
solver's tolerance), and by the implicit function theorem
    dY/dx = (I - dt dF/dY)^-1 dt dF/dx,  F = sum_r stoich_r theta_r R_r(Y, rho, T),  x = T, rho,
so dS/dT and dS/drho are exact at the converged Y.  The plasma that screens the rates, and
the abar and zbar of the neutrino losses, are those of the step's starting composition
(as the EOS's: ``source.py``), so each burn computes its rate constants once and Newton
only re-assembles dY/dt.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .neutrinos import neutrino_loss, neutrino_loss_value
from .rates import assemble_rhs, rate_constants, rate_derivative, rhs

MAX_ITERATIONS = 40
TOLERANCE = 1e-12  # max |dX| of a Newton update (mass fraction), a converged burn


@nb.njit(cache=True, error_model="numpy")
def _solve(m, b, work, x):
    """x = m^-1 b by Gaussian elimination with partial pivoting (m, b copied into ``work``)."""
    n = b.size
    for i in range(n):
        for j in range(n):
            work[i, j] = m[i, j]
        work[i, n] = b[i]
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(work[r, c]) > abs(work[p, c]):
                p = r
        if p != c:
            for j in range(c, n + 1):
                work[c, j], work[p, j] = work[p, j], work[c, j]
        inv = 1.0 / work[c, c]
        for r in range(c + 1, n):
            f = work[r, c] * inv
            if f != 0.0:
                for j in range(c, n + 1):
                    work[r, j] -= f * work[c, j]
    for i in range(n - 1, -1, -1):
        acc = work[i, n]
        for j in range(i + 1, n):
            acc -= work[i, j] * x[j]
        x[i] = acc / work[i, i]


@nb.njit(cache=True, parallel=True, error_model="numpy")
def start_terms(rho0, temp0, y0, dt, theta, theta_nu, abar, zbar, z, reactants, stoich, prefactor, dens_exp,
                set_start, sets, screen, pairs, code, with_neutrinos, known, enu_known):
    """The step's known parts: Y0 + dt sum_r (1 - theta_r) stoich_r R_r(Y0, rho0, T0) into
    ``known`` (theta per reaction) and (1 - theta_nu) dt eps_nu(rho0, T0) into ``enu_known``
    (the same for every residual of a step)."""
    n, ns = y0.shape
    nr = reactants.shape[0]
    for i in nb.prange(n):
        ydot = np.empty(ns)
        jyy = np.empty((ns, ns))
        k = np.empty(nr)
        dk_dt = np.empty(nr)
        dk_drho = np.empty(nr)
        scr = np.empty((pairs.shape[0], 4))
        for s in range(ns):
            known[i, s] = y0[i, s]
        enu_known[i] = 0.0
        if np.min(theta) < 1.0:
            rate_constants(rho0[i], temp0[i], y0[i], z, reactants, prefactor, dens_exp, set_start, sets, screen,
                           pairs, code, k, dk_dt, dk_drho, scr)
            for r in range(nr):
                k[r] *= 1.0 - theta[r]
            assemble_rhs(y0[i], k, reactants, stoich, ydot, jyy, False)
            for s in range(ns):
                known[i, s] += dt * ydot[s]
        if with_neutrinos and theta_nu < 1.0:
            enu_known[i] = (1.0 - theta_nu) * dt * neutrino_loss_value(rho0[i], temp0[i], abar[i], zbar[i])


@nb.njit(cache=True, parallel=True, error_model="numpy")
def burn_particles(known, enu_known, rho, temp, y0, y_guess, theta, dt, w_nu, abar, zbar, z, a, defect, reactants, stoich,
                   prefactor, dens_exp, set_start, sets, screen, pairs, code, with_neutrinos, with_derivatives, y1,
                   source, ds_dt, ds_drho, e_nu, iterations):
    """The burn of every particle (module docstring; ``known``, ``enu_known`` from
    ``start_terms``, theta per reaction, w_nu = theta_nu dt; Newton starts at
    ``y_guess``, and an update that would make an abundance negative takes it to a tenth
    of its value instead) into ``y1`` (n, ns), the
    energy source ``source`` (erg/g over the step), with ``with_derivatives`` its ``ds_dt``,
    ``ds_drho`` (else left as they are), the neutrino energy ``e_nu`` (erg/g) and Newton's
    ``iterations`` (-1: no convergence)."""
    n, ns = y0.shape
    nr = reactants.shape[0]
    for i in nb.prange(n):
        y = y_guess[i].copy()
        ydot = np.empty(ns)
        jyy = np.empty((ns, ns))
        m = np.empty((ns, ns))
        work = np.empty((ns, ns + 1))
        g = np.empty(ns)
        dy = np.empty(ns)
        k = np.empty(nr)
        dk_dt = np.empty(nr)
        dk_drho = np.empty(nr)
        scr = np.empty((pairs.shape[0], 4))
        rate_constants(rho[i], temp[i], y0[i], z, reactants, prefactor, dens_exp, set_start, sets, screen, pairs,
                       code, k, dk_dt, dk_drho, scr)
        for r in range(nr):  # the end state's share of each reaction
            k[r] *= theta[r]
            dk_dt[r] *= theta[r]
            dk_drho[r] *= theta[r]
        done = -1
        for it in range(MAX_ITERATIONS):
            assemble_rhs(y, k, reactants, stoich, ydot, jyy, True)
            for s in range(ns):
                for j in range(ns):
                    m[s, j] = -dt * jyy[s, j]
                m[s, s] += 1.0
                g[s] = known[i, s] + dt * ydot[s] - y[s]
            _solve(m, g, work, dy)
            change = 0.0
            for s in range(ns):
                new = y[s] + dy[s]
                if new < 0.0:
                    new = 0.1 * y[s]
                change = max(change, abs(new - y[s]) * a[s])
                y[s] = new
            if change < TOLERANCE:
                done = it + 1
                break
        iterations[i] = done
        src = 0.0
        for s in range(ns):
            y1[i, s] = y[s]
            src -= defect[s] * (y[s] - y0[i, s])
        enu = enu_known[i]
        if with_neutrinos and not with_derivatives:
            enu += w_nu * neutrino_loss_value(rho[i], temp[i], abar[i], zbar[i])
        if not with_derivatives:
            source[i] = src - enu
            e_nu[i] = enu
            continue
        assemble_rhs(y, k, reactants, stoich, ydot, jyy, True)
        for s in range(ns):
            for j in range(ns):
                m[s, j] = -dt * jyy[s, j]
            m[s, s] += 1.0
        dy_dt = np.empty(ns)
        dy_drho = np.empty(ns)
        rate_derivative(y, dk_dt, reactants, stoich, g)
        for s in range(ns):
            g[s] *= dt
        _solve(m, g, work, dy_dt)
        rate_derivative(y, dk_drho, reactants, stoich, g)
        for s in range(ns):
            g[s] *= dt
        _solve(m, g, work, dy_drho)
        st = 0.0
        sr = 0.0
        for s in range(ns):
            st -= defect[s] * dy_dt[s]
            sr -= defect[s] * dy_drho[s]
        if with_neutrinos:
            snu, dsnu_dt, dsnu_drho = neutrino_loss(rho[i], temp[i], abar[i], zbar[i])
            enu += w_nu * snu
            src -= enu
            st -= w_nu * dsnu_dt
            sr -= w_nu * dsnu_drho
        source[i] = src
        ds_dt[i] = st
        ds_drho[i] = sr
        e_nu[i] = enu


@nb.njit(cache=True, parallel=True, error_model="numpy")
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
