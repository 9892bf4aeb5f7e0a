"""Reaction rates of the burning network, dY/dt and its exact derivatives.

Each reaction r (``network_data.py``) with reactants j and REACLIB sets s runs at
    R_r = c_r rho^(n_r) prod_j Y_j  sum_s lambda_s(T9)  prod_pairs f_pair,
    ln lambda_s = a0 + a1/T9 + a2 T9^(-1/3) + a3 T9^(1/3) + a4 T9 + a5 T9^(5/3) + a6 ln T9
(Cyburt et al. 2010, ApJS 189, 240, eq. 1), with pynucastro's prefactor c_r (1/n! for n
identical reactants), density exponent n_r and screening enhancement f (``screening.py``;
triple alpha screened as 4He+4He and 4He+8Be).  Then
    dY_k/dt = sum_r (N_prod(k, r) - N_react(k, r)) R_r,
    eps_nuc = -N_A c^2 sum_k dY_k/dt m_k  (erg/g/s),
with m_k the nuclear mass less A_k m(12C)/12 (the same sum where baryons are conserved,
with less cancellation).  The derivatives in Y, T and rho are analytic: the REACLIB fits
term by term, the screening through its own T and n_e derivatives (n_e = rho sum Z_k Y_k
/ m_u), so the composition Jacobian carries screening's composition dependence too
(Chugunov 2007; screen5's composition dependence is left out of dY/dY, see ``rhs``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from ...units import AMU
from . import network_data as data
from .screening import chugunov_2007, screen5

MEV_ERG = 1.602176634e-6           # erg per MeV (CODATA 2018 exact eV)
N_AVOGADRO = 6.02214076e23         # 1/mol (exact)
SCREENING_CODES = {"none": 0, "chugunov_2007": 1, "screen5": 2}


@dataclass(frozen=True)
class Network:
    """The reactions as arrays for the numba kernels (built once from ``network_data``)."""

    species: tuple
    a: np.ndarray            # (ns,) mass numbers
    z: np.ndarray            # (ns,) charges
    mass_defect: np.ndarray  # (ns,) erg per mol: N_A (m_k - A_k m(12C)/12) c^2
    reactants: np.ndarray    # (nr, 3) species indices, -1 padded
    stoich: np.ndarray       # (nr, ns) net N_prod - N_react
    prefactor: np.ndarray    # (nr,)
    dens_exp: np.ndarray     # (nr,)
    set_start: np.ndarray    # (nr + 1,) into ``sets``
    sets: np.ndarray         # (nsets, 7) REACLIB coefficients
    screen: np.ndarray       # (nr, 2) indices into ``pairs``, -1 padded
    pairs: np.ndarray        # (npairs, 4) z1, a1, z2, a2
    names: tuple
    q_mev: np.ndarray

    @property
    def n_species(self) -> int:
        return len(self.species)

    def index(self, name: str) -> int:
        return self.species.index(name)


def load_network() -> Network:
    """The network of ``network_data`` as arrays."""
    ns, nr = len(data.SPECIES), len(data.REACTIONS)
    a = np.array(data.A, np.float64)
    m12 = data.MASS_MEV[data.SPECIES.index("c12")] / 12.0
    defect = N_AVOGADRO * MEV_ERG * (np.array(data.MASS_MEV) - a * m12)
    reactants = -np.ones((nr, 3), np.int64)
    stoich = np.zeros((nr, ns))
    screen = -np.ones((nr, 2), np.int64)
    starts, sets = [0], []
    for r, (_, react, prod, _, _, _, rsets, screens) in enumerate(data.REACTIONS):
        reactants[r, :len(react)] = react
        for k in react:
            stoich[r, k] -= 1.0
        for k in prod:
            stoich[r, k] += 1.0
        sets.extend(rsets)
        starts.append(len(sets))
        screen[r, :len(screens)] = screens
    return Network(tuple(data.SPECIES), a, np.array(data.Z, np.float64), defect, reactants, stoich,
                   np.array([r[3] for r in data.REACTIONS]), np.array([float(r[4]) for r in data.REACTIONS]),
                   np.array(starts, np.int64), np.array(sets, np.float64), screen,
                   np.array(data.SCREEN_PAIRS, np.float64), tuple(r[0] for r in data.REACTIONS),
                   np.array([r[5] for r in data.REACTIONS]))


@nb.njit(cache=True, error_model="numpy")
def _reaclib(sets, start, stop, t9):
    """sum_s lambda_s(T9) and its d/dT9."""
    t9i = 1.0 / t9
    t913 = t9 ** (1.0 / 3.0)
    t9m13 = 1.0 / t913
    t953 = t9 * t913 * t913
    lt9 = np.log(t9)
    lam = 0.0
    dlam = 0.0
    for s in range(start, stop):
        a = sets[s]
        v = np.exp(a[0] + a[1] * t9i + a[2] * t9m13 + a[3] * t913 + a[4] * t9 + a[5] * t953 + a[6] * lt9)
        dlnv = (-a[1] * t9i * t9i - a[2] / 3.0 * t9m13 * t9i + a[3] / 3.0 * t913 * t9i + a[4]
                + 5.0 / 3.0 * a[5] * t913 * t913 + a[6] * t9i)
        lam += v
        dlam += v * dlnv
    return lam, dlam


@nb.njit(cache=True, error_model="numpy")
def _pair_screening(code, pairs, temp, rho, y, z, out):
    """ln f and its d/dT, d/drho (fixed Y) and d/dn_e (Chugunov only) per screened pair:
    out[p] = (ln f, dT, drho, dne)."""
    ytot = 0.0
    zy = 0.0
    z2y = 0.0
    for k in range(y.size):
        ytot += y[k]
        zy += z[k] * y[k]
        z2y += z[k] * z[k] * y[k]
    n_e = rho * zy / AMU
    for p in range(pairs.shape[0]):
        z1, a1, z2, a2 = pairs[p, 0], pairs[p, 1], pairs[p, 2], pairs[p, 3]
        if code == 1:
            lnf, dt, dne = chugunov_2007(temp, n_e, z1, a1, z2, a2)
            out[p, 0], out[p, 1], out[p, 2], out[p, 3] = lnf, dt, dne * n_e / rho, dne
        elif code == 2:
            lnf, dt, drho = screen5(temp, rho, zy / ytot, z2y / ytot, ytot, z1, a1, z2, a2)
            out[p, 0], out[p, 1], out[p, 2], out[p, 3] = lnf, dt, drho, 0.0
        else:
            out[p, 0], out[p, 1], out[p, 2], out[p, 3] = 0.0, 0.0, 0.0, 0.0


@nb.njit(cache=True, error_model="numpy")
def rhs(rho, temp, y, z, a, reactants, stoich, prefactor, dens_exp, set_start, sets, screen, pairs, code,
        ydot, dydot_dy, dydot_dt, dydot_drho, scr):
    """dY/dt of one zone into ``ydot`` and its derivatives d/dY (ns, ns), d/dT, d/drho.
    ``scr``: (npairs, 4) scratch.  Screening's composition dependence enters d/dY through
    n_e for Chugunov 2007 (exact); for screen5 it is left out (Newton's matrix only)."""
    ns = y.size
    t9 = temp * 1e-9
    _pair_screening(code, pairs, temp, rho, y, z, scr)
    ydot[:] = 0.0
    dydot_dy[:, :] = 0.0
    dydot_dt[:] = 0.0
    dydot_drho[:] = 0.0
    for r in range(reactants.shape[0]):
        lam, dlam = _reaclib(sets, set_start[r], set_start[r + 1], t9)
        lnf = 0.0
        dlnf_dt = 0.0
        dlnf_drho = 0.0
        dlnf_dne = 0.0
        for q in range(2):
            p = screen[r, q]
            if p >= 0:
                lnf += scr[p, 0]
                dlnf_dt += scr[p, 1]
                dlnf_drho += scr[p, 2]
                dlnf_dne += scr[p, 3]
        base = prefactor[r] * rho ** dens_exp[r] * lam * np.exp(lnf)
        prod = 1.0
        for q in range(3):
            j = reactants[r, q]
            if j >= 0:
                prod *= y[j]
        rate = base * prod
        drate_dt = rate * (dlnf_dt + 1e-9 * (dlam / lam if lam > 0.0 else 0.0))
        drate_drho = rate * (dens_exp[r] / rho + dlnf_drho)
        for k in range(ns):
            nu = stoich[r, k]
            if nu == 0.0:
                continue
            ydot[k] += nu * rate
            dydot_dt[k] += nu * drate_dt
            dydot_drho[k] += nu * drate_drho
            for q in range(3):  # product rule over the reactants (repeats included)
                j = reactants[r, q]
                if j < 0:
                    continue
                others = base
                for s in range(3):
                    i = reactants[r, s]
                    if i >= 0 and s != q:
                        others *= y[i]
                dydot_dy[k, j] += nu * others
            if dlnf_dne != 0.0:
                for j in range(ns):  # screening through n_e = rho sum_j Z_j Y_j / m_u
                    dydot_dy[k, j] += nu * rate * dlnf_dne * rho * z[j] / AMU


def zone_rhs(net: Network, rho: float, temp: float, y: np.ndarray, screening: str = "chugunov_2007"):
    """(dY/dt, d/dY, d/dT, d/drho) of one zone (a convenience for tests and references)."""
    ns = net.n_species
    out = (np.zeros(ns), np.zeros((ns, ns)), np.zeros(ns), np.zeros(ns))
    rhs(float(rho), float(temp), np.asarray(y, np.float64), net.z, net.a, net.reactants, net.stoich,
        net.prefactor, net.dens_exp, net.set_start, net.sets, net.screen, net.pairs,
        SCREENING_CODES[screening], *out, np.zeros((len(net.pairs), 4)))
    return out


def energy_rate(net: Network, ydot: np.ndarray) -> float:
    """eps_nuc = -N_A c^2 sum_k dY_k/dt m_k (erg/g/s)."""
    return float(-np.dot(net.mass_defect, ydot))


@nb.njit(cache=True, error_model="numpy")
def rate_constants(rho, temp, y, z, reactants, prefactor, dens_exp, set_start, sets, screen, pairs, code,
                   k, dk_dt, dk_drho, scr):
    """k_r = c_r rho^(n_r) lambda_r(T) f_r (every factor of R_r but the abundances) and its d/dT,
    d/drho, with the screening at the plasma of abundances ``y`` (a burn takes its step's
    starting composition here: ``burn.py``)."""
    t9 = temp * 1e-9
    _pair_screening(code, pairs, temp, rho, y, z, scr)
    for r in range(reactants.shape[0]):
        lam, dlam = _reaclib(sets, set_start[r], set_start[r + 1], t9)
        lnf = 0.0
        dlnf_dt = 0.0
        dlnf_drho = 0.0
        for q in range(2):
            p = screen[r, q]
            if p >= 0:
                lnf += scr[p, 0]
                dlnf_dt += scr[p, 1]
                dlnf_drho += scr[p, 2]
        kr = prefactor[r] * rho ** dens_exp[r] * lam * np.exp(lnf)
        k[r] = kr
        dk_dt[r] = kr * (dlnf_dt + 1e-9 * (dlam / lam if lam > 0.0 else 0.0))
        dk_drho[r] = kr * (dens_exp[r] / rho + dlnf_drho)


@nb.njit(cache=True, error_model="numpy")
def assemble_rhs(y, k, reactants, stoich, ydot, dydot_dy, want_jacobian):
    """dY/dt = sum_r stoich_r k_r prod_j Y_j at fixed rate constants k, and (``want_jacobian``)
    d/dY by the product rule over the reactants."""
    ns = y.size
    ydot[:] = 0.0
    if want_jacobian:
        dydot_dy[:, :] = 0.0
    for r in range(reactants.shape[0]):
        j0, j1, j2 = reactants[r, 0], reactants[r, 1], reactants[r, 2]
        y0 = y[j0]
        y1 = y[j1] if j1 >= 0 else 1.0
        y2 = y[j2] if j2 >= 0 else 1.0
        rate = k[r] * y0 * y1 * y2
        for s in range(ns):
            nu = stoich[r, s]
            if nu == 0.0:
                continue
            ydot[s] += nu * rate
            if want_jacobian:
                c = nu * k[r]
                dydot_dy[s, j0] += c * y1 * y2
                if j1 >= 0:
                    dydot_dy[s, j1] += c * y0 * y2
                if j2 >= 0:
                    dydot_dy[s, j2] += c * y0 * y1


@nb.njit(cache=True, error_model="numpy")
def rate_derivative(y, dk, reactants, stoich, out):
    """sum_r stoich_r dk_r prod_j Y_j: dY/dt's derivative along a rate-constant derivative dk."""
    out[:] = 0.0
    for r in range(reactants.shape[0]):
        j1, j2 = reactants[r, 1], reactants[r, 2]
        rate = dk[r] * y[reactants[r, 0]] * (y[j1] if j1 >= 0 else 1.0) * (y[j2] if j2 >= 0 else 1.0)
        for s in range(y.size):
            out[s] += stoich[r, s] * rate
