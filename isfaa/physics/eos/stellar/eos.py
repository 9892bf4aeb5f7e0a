"""Stellar EOS: ideal ions + electron-positron Fermi gas (Helmholtz table) + radiation."""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ....units import A_RADIATION, AMU, H_PLANCK, K_BOLTZMANN
from ..base import EOSRangeError, EOSState
from ..cold_electrons import cold_energy_derivatives
from .composition import NUCLIDES, Composition
from .coulomb import A1, coupling_coefficient
from .interp import invert_kernel, state_kernel, thermo_kernel
from .table import HelmTable, TableGrid, load_table


@dataclass
class ThermoState:
    """State at (rho, T), CGS.  ``energy`` is the specific internal energy without the
    rest mass of the net electrons (pairs count 2 m_e c^2 each, as pynucastro/Helmholtz);
    derivatives at fixed T (``*_drho``) or fixed rho (``*_dT``); ``du_dT`` = c_v."""

    pressure: np.ndarray
    energy: np.ndarray
    entropy: np.ndarray
    dp_drho: np.ndarray
    dp_dT: np.ndarray
    du_drho: np.ndarray
    du_dT: np.ndarray
    gamma1: np.ndarray
    sound_speed: np.ndarray


@dataclass(frozen=True)
class StellarEOS:
    """Fully ionised stellar plasma at (rho, T) or (rho, u), CGS.

    P = P_ion + P_pair + P_rad,  e = 3/2 k T / (abar m_u) + e_pair + a T^4 / rho.
    Ions: ideal gas.  Electrons + positrons: Fermi gas of arbitrary degeneracy and
    relativity (Cox & Giuli 1968 ch. 24), through a biquintic Hermite table of the pair
    free energy per volume F(rho ye, T) (Timmes & Swesty 2000, ApJS 126, 501; the table
    is computed by our own Fermi-Dirac quadrature, ``fermi.py``, and cached on disk), so
    every derivative is an exact derivative of one interpolant (thermodynamically
    consistent).  Energies exclude the rest mass of the net electrons and count 2 m_e c^2
    per pair, as pynucastro and Helmholtz.  Radiation: a T^4 / 3 (``radiation=False``
    drops it).  Coulomb (ion-ion) correction, off by default as in pynucastro's StellarEOS:
    ``coulomb=True`` adds the liquid one-component plasma of the mean ion (Potekhin &
    Chabrier 2000; ``coulomb.py``), e.g. -1.7 % in P at the centre of a 1.2 Msun C/O white
    dwarf; where it would make P <= 0 (cold, dilute matter, which is not fully ionised)
    ``thermo`` and ``state`` raise EOSRangeError.

    Range: rho ye in [1e-6, 1e12] g/cm^3, T in [1e3, 1e11] K (``TableGrid``).  Densities
    outside raise ValueError; temperatures outside are extrapolated by the edge cell's
    polynomial in ``thermo`` (consistent, inaccurate), and the inversions T(rho, u),
    T(rho, P) are clamped to [T_min, T_max].  In cold degenerate
    matter u and P barely depend on T, so T(rho, u) is determined only to
    ~1e-14 / (d ln u / d ln T) and ``internal_energy(rho, P)`` is ill-conditioned.
    """

    composition: Composition
    radiation: bool = True
    grid: TableGrid = TableGrid()
    coulomb: bool = False
    name: str = "stellar"
    takes_temperature_guess = True  # state(..., t_guess=...): see Physics.eos_state
    _table: HelmTable = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_table", load_table(self.grid))

    # -- internals ---------------------------------------------------------------------
    @functools.cached_property
    def _kernel_args(self):
        tab = self._table
        g = tab.grid
        gd = np.concatenate(([g.log_d_min, g.per_decade_d], tab.d))
        gt = np.concatenate(([g.log_t_min, g.per_decade_t], tab.t))
        rgas = K_BOLTZMANN / (self.composition.abar * AMU)
        arad = A_RADIATION if self.radiation else 0.0
        return tab.data, gd, gt, float(self.composition.ye), rgas, arad

    @functools.cached_property
    def _coulomb_coefficient(self) -> float:
        """g in Gamma = g rho^(1/3) / T for the composition's mean ion; 0 without Coulomb."""
        c = self.composition
        return float(coupling_coefficient(c.ye, c.abar)) if self.coulomb else 0.0

    def _check_pressure(self, pressure, rho, temp) -> None:
        """EOSRangeError where the Coulomb term leaves P <= 0."""
        if self.coulomb and pressure.size and not pressure.min() > 0.0:
            k = int(np.argmin(pressure))
            raise EOSRangeError(f"StellarEOS(coulomb=True): P <= 0 at rho = {rho[k]:.3g} g/cm^3, "
                                f"T = {temp[k]:.3g} K (the Coulomb term of a fully ionised plasma "
                                f"exceeds the thermal pressure: such matter is not fully ionised); "
                                f"use coulomb=False or stay at higher T or rho")

    @property
    def t_min(self) -> float:
        return float(self._table.t[0])

    @property
    def t_max(self) -> float:
        return float(self._table.t[-1])

    @staticmethod
    def _flat(*arrays, positive=(True, True)):
        """Broadcast and flatten; ValueError unless finite (and > 0 where ``positive``)."""
        b = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
        for k, (x, pos) in enumerate(zip(b, positive)):
            bad = ~np.isfinite(x) | (x <= 0.0) if pos else ~np.isfinite(x)
            if bad.any():
                what = ("density", "second argument")[min(k, 1)]
                raise EOSRangeError(f"StellarEOS: {bad.sum()} non-finite{' or non-positive' if pos else ''} "
                                 f"{what} value(s), e.g. {x[bad].ravel()[0]!r}")
        return b[0].shape, [np.ascontiguousarray(x.ravel()) for x in b]

    def _check_density(self, rho, ye=None):
        """EOSRangeError if rho ye leaves the table (extrapolation would be garbage);
        ``ye`` per state, or the composition's."""
        d_lo, d_hi = self._table.d[0], self._table.d[-1]
        d = rho * (self.composition.ye if ye is None else ye)
        lo, hi = d.min(initial=np.inf), d.max(initial=-np.inf)
        if lo < d_lo * (1.0 - 1e-12) or hi > d_hi * (1.0 + 1e-12):
            raise EOSRangeError(f"StellarEOS: density outside the table, rho ye in [{lo:.3g}, "
                             f"{hi:.3g}] g/cm^3 but it must lie in [{d_lo:.3g}, {d_hi:.3g}]; "
                             f"widen it with StellarEOS(..., grid=TableGrid(log_d_min=..., "
                             f"log_d_max=...)) or floor the density")
        return rho

    @functools.cached_property
    def _ion_entropy0(self) -> float:
        """s_ion = s_ion0 + R (3/2 ln T - ln rho): Sackur-Tetrode for the ideal ion mixture
        (erg/g/K), s_ion0 = sum_i R_i [5/2 - ln(X_i / m_i) + 3/2 ln(2 pi m_i k / h^2)],
        R_i = X_i k / m_i, m_i = A_i m_u; no spin factors."""
        s0 = 0.0
        for name, x in self.composition.mass_fractions.items():
            m = NUCLIDES[name][0] * AMU
            r_i = x * K_BOLTZMANN / m
            s0 += r_i * (2.5 - np.log(x / m) + 1.5 * np.log(2.0 * np.pi * m * K_BOLTZMANN / H_PLANCK**2))
        return float(s0)

    # -- public API --------------------------------------------------------------------
    def thermo(self, rho, temp) -> ThermoState:
        """All quantities at density rho (g/cm^3) and temperature T (K)."""
        shape, (r, t) = self._flat(rho, temp)
        self._check_density(r)
        res = np.empty((9, r.size))
        tab, gd, gt, ye, rgas, arad = self._kernel_args
        thermo_kernel(tab, gd, gt, r, t, ye, rgas, arad, self._coulomb_coefficient, self._ion_entropy0, res)
        self._check_pressure(res[0], r, t)
        return ThermoState(*(res[k].reshape(shape) for k in range(9)))

    def temperature(self, rho, u, t_guess=None):
        """T with e(rho, T) = u; u below e(rho, T_min) gives T_min (degenerate floor),
        above e(rho, T_max) gives T_max.  ``t_guess`` (optional) skips the cell search."""
        shape, (r, uu) = self._flat(rho, u, positive=(True, False))
        self._check_density(r)
        tg = np.zeros_like(r) if t_guess is None else self._flat(t_guess, r)[1][0]
        out = np.empty_like(r)
        tab, gd, gt, ye, rgas, arad = self._kernel_args
        invert_kernel(tab, gd, gt, r, uu, ye, rgas, arad, self._coulomb_coefficient, 0, tg, out)
        return out.reshape(shape)

    def state(self, rho, u, t_guess=None, ye=None, abar=None) -> EOSState:
        """SPH interface: P, c_s, (dP/drho)_u = P_rho - P_T u_rho/u_T, (dP/du)_rho = P_T/u_T,
        T, (dc/drho)_u, (dc/du)_rho, (dT/du)_rho = 1/u_T and (dT/drho)_u = -u_rho/u_T (exact derivatives of the interpolant, with
        c^2 = (dP/drho)_u + P/rho^2 (dP/du)_rho = Gamma1 P / rho).  ``ye`` and ``abar``:
        per-state composition (e.g. accreted matter mixed in), else the EOS's own; the
        electron table depends on rho ye only and the ions on abar, so any mixture of
        fully ionised nuclides is exact (with ``coulomb=True`` the Coulomb term takes the
        mixture's mean ion, zbar = ye abar)."""
        shape, (r, uu) = self._flat(rho, u, positive=(True, False))
        tab, gd, gt, ye0, rgas0, arad = self._kernel_args
        ye_k = np.full(r.size, ye0) if ye is None else self._flat(ye, r)[1][0]
        abar_k = None if abar is None else self._flat(abar, r)[1][0]
        rgas_k = np.full(r.size, rgas0) if abar is None else K_BOLTZMANN / (abar_k * AMU)
        if not self.coulomb:
            g_k = np.zeros(r.size)
        elif ye is None and abar is None:
            g_k = np.full(r.size, self._coulomb_coefficient)
        else:
            g_k = coupling_coefficient(ye_k, self.composition.abar if abar is None else abar_k)
        self._check_density(r, None if ye is None else ye_k)
        tg = np.zeros_like(r) if t_guess is None else self._flat(t_guess, r)[1][0]
        res = np.empty((9, r.size))
        state_kernel(tab, gd, gt, r, uu, ye_k, rgas_k, arad, g_k, tg, res)
        self._check_pressure(res[0], r, res[4])
        c = [res[k].reshape(shape) for k in range(9)]
        return EOSState(*c)

    def cold_energy(self, rho, ye=None, abar=None):
        """(u_c, du_c/drho, d^2u_c/drho^2): the electrons' energy at T = 0 (Chandrasekhar's gas,
        ``cold_electrons.py``; the pair energy's T -> 0 limit, rest mass excluded as here), with
        ``coulomb=True`` plus the Coulomb energy's T-independent Madelung part A1 Gamma R T =
        A1 g R rho^(1/3) (``coulomb.py``); ``ye``, ``abar`` per state or the composition's.  The
        cold part of u that an implicit step's thermal unknown u - u_c leaves out
        (``integrators/implicit/energy.py``)."""
        ye = self.composition.ye if ye is None else np.asarray(ye)
        u, g, dg = cold_energy_derivatives(rho, 1.0 / ye)
        if self.coulomb:
            abar = self.composition.abar if abar is None else np.asarray(abar)
            rho = np.asarray(rho, dtype=float)
            madelung = A1 * coupling_coefficient(ye, abar) * K_BOLTZMANN / (abar * AMU) * np.cbrt(rho)
            u, g, dg = u + madelung, g + madelung / (3.0 * rho), dg - 2.0 * madelung / (9.0 * rho**2)
        return u, g, dg

    def temperature_from_pressure(self, rho, pressure):
        """T with P(rho, T) = pressure (clamped to the table's T range)."""
        shape, (r, p) = self._flat(rho, pressure)
        self._check_density(r)
        out = np.empty_like(r)
        tab, gd, gt, ye, rgas, arad = self._kernel_args
        invert_kernel(tab, gd, gt, r, p, ye, rgas, arad, self._coulomb_coefficient, 1, np.zeros_like(r), out)
        return out.reshape(shape)

    def internal_energy(self, rho, pressure):
        """u giving ``pressure`` at ``rho``: T from P at fixed rho, then u(rho, T)
        (P below P(rho, T_min), e.g. a cold degenerate star's pressure: u at T_min)."""
        t = self.temperature_from_pressure(rho, pressure)
        return self.thermo(rho, t).energy

    def isothermal_pressure(self, rho, temp):
        """(P, dP/drho at fixed T), for 1D hydrostatic models."""
        s = self.thermo(rho, temp)
        return s.pressure, s.dp_drho

    def energy(self, rho, temp):
        """Specific internal energy u(rho, T) (erg/g), for initial conditions."""
        return self.thermo(rho, temp).energy
