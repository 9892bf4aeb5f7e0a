"""``NuclearBurning``: the burning term a scene switches on.

Each particle carries its mass fractions X (``ParticleSet.xmass``, one column per species
of ``network_data.SPECIES``); the EOS reads Y_e and abar from them.  Burning is a source
local to each particle, taken over a whole step (``burn.py``):
- implicit integrator: the step's energy source S(rho_1, T_1) enters the energy residual,
  F_u = ... - S, and its exact dS/du, dS/drho the Newton matrix's diagonal block; the
  composition follows its own backward-Euler solve nested in every residual evaluation;
- explicit integrator: the same burn at the end of each step, self-heating (T found with
  the burn's heat by Newton on u), operator-split from the hydrodynamics;
- both: the step is bounded by ``max_dlnT`` (|dT/dt| dt <= max_dlnT T at the step's start,
  dT/dt = (eps_nuc - eps_nu) / c_v), so a runaway's timing is resolved, not only Newton's
  convergence.
The EOS sees the composition of the step's start (Y_e and abar change by < 1e-3 per step
at max_dlnT = 0.005).  Energy bookkeeping: each step's released energy and neutrino losses
(erg, summed over particles) go into the run's series ``e_nuc`` and ``e_nu``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .burn import burn_particles, heating_rates, start_terms
from .rates import SCREENING_CODES, Network, load_network


LIGHT_SPECIES = ("p", "he4")  # their captures (lifetimes 1e-9-1e-3 s at ignition) are backward Euler in the burn


class CompositionError(ValueError):
    """A composition the network cannot take (unknown nuclide, fractions not summing to 1)."""


@dataclass(frozen=True)
class BurnStep:
    """One step's burn of every particle: end mass fractions, energy source S (erg/g over
    the step, neutrinos subtracted) with dS/dT and dS/drho, neutrino energy lost (erg/g)."""

    xmass: np.ndarray
    source: np.ndarray
    ds_dt: np.ndarray
    ds_drho: np.ndarray
    e_nu: np.ndarray

    def released(self, mass: np.ndarray, x0: np.ndarray, net: Network) -> float:
        """Nuclear energy released over the step (erg), from the abundance change."""
        dy = (self.xmass - x0) / net.a
        return float(-np.sum(mass * (dy @ net.mass_defect)))

    def lost(self, mass: np.ndarray) -> float:
        return float(np.sum(mass * self.e_nu))


@dataclass(frozen=True)
class BurnStart:
    """A step's start for the burn: molar abundances Y0, the known parts (``burn.start_terms``),
    the start composition's abar, zbar (the screening's and the losses'), and dt."""

    y0: np.ndarray
    known: np.ndarray      # of the burning particles (rows ``active``) only, as are abar, zbar
    enu_known: np.ndarray
    abar: np.ndarray
    zbar: np.ndarray
    dt: float
    active: np.ndarray     # rows at or above ``min_temperature`` at the step's start


@dataclass(frozen=True)
class NuclearBurning:
    """The carbon-burning network with screening and thermal neutrino losses (module
    docstring).  ``screening``: chugunov_2007 | screen5 | none; ``max_dlnT``: the largest
    fractional temperature change per step the step control allows; ``theta``: the burn's
    weight of the step's end for fuel, ash and the neutrino losses (``burn.py``: 1/2
    trapezoidal, 1 backward Euler; the light particles' captures take 1 always);
    ``min_temperature``: particles colder than this at a step's start neither burn nor lose
    neutrinos over it (at <= 1e8 K and 1e6-2.6e9 g/cc, eps_nuc <= 3e-6 and eps_nu <= 30
    erg/g/s, a fraction <= 3e-10 of the ions' heat per 1e4 s), so a star's cold envelope
    pays nothing for the burning."""

    screening: str = "chugunov_2007"
    neutrinos: bool = True
    max_dlnT: float = 0.005
    theta: float = 0.5
    min_temperature: float = 1e8
    network: Network = field(default_factory=load_network)
    name: str = "burning"

    def __post_init__(self) -> None:
        if self.screening not in SCREENING_CODES:
            raise ValueError(f"screening must be one of {', '.join(SCREENING_CODES)}, got '{self.screening}'")
        if not 0.5 <= self.theta <= 1.0:
            raise ValueError(f"burn theta must be in [0.5, 1], got {self.theta}")
        if not 0.0 < self.max_dlnT <= 0.5:
            raise ValueError(f"max_dlnT must be in (0, 0.5], got {self.max_dlnT}")

    @property
    def species(self) -> tuple:
        return self.network.species

    @property
    def reaction_theta(self) -> np.ndarray:
        """The burn's weight per reaction: 1 for the captures of the light particles
        (``LIGHT_SPECIES`` among the reactants), ``theta`` for the rest (``burn.py``)."""
        light = [self.species.index(s) for s in LIGHT_SPECIES]
        return np.array([1.0 if np.isin(row, light).any() else self.theta for row in self.network.reactants])

    # -- composition ----------------------------------------------------------------
    def mass_fractions(self, spec: str) -> np.ndarray:
        """Mass fractions from 'C12:0.5,O16:0.5' (case-insensitive nuclide names of the
        network; the fractions must sum to 1 within 1e-6)."""
        x = np.zeros(self.network.n_species)
        for item in filter(None, (s.strip() for s in spec.split(","))):
            name, sep, value = item.partition(":")
            key = name.strip().lower()
            if not sep or key not in self.species:
                raise CompositionError(f"composition entry '{item}': expected NUCLIDE:FRACTION with NUCLIDE one of "
                                       f"{', '.join(self.species)}")
            try:
                x[self.species.index(key)] += float(value)
            except ValueError:
                raise CompositionError(f"composition entry '{item}': fraction '{value}' is not a number") from None
        if not np.all(np.isfinite(x)):
            raise CompositionError(f"composition '{spec}': every fraction must be a finite number")
        if np.any(x < 0):
            bad = ", ".join(f"{s}:{v:g}" for s, v in zip(self.species, x) if v < 0)
            raise CompositionError(f"composition '{spec}': fractions must be >= 0, got {bad}")
        if abs(x.sum() - 1.0) > 1e-6:
            raise CompositionError(f"composition '{spec}': fractions must be >= 0 and sum to 1, got sum {x.sum():.6g}")
        return x / x.sum()

    def moments(self, xmass: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Y_e, abar, zbar) of mass fractions (n, ns): abar = 1/sum X/A, zbar = abar sum X Z/A."""
        y = xmass / self.network.a
        ytot = y.sum(axis=1)
        ye = y @ self.network.z
        return ye, 1.0 / ytot, ye / ytot

    # -- the burn ---------------------------------------------------------------------
    def burning_rows(self, temp: np.ndarray) -> np.ndarray:
        """Rows of the particles that burn: at or above ``min_temperature``."""
        return np.flatnonzero(np.asarray(temp) >= self.min_temperature)

    def _args(self):
        net = self.network
        return (net.z, net.a, net.mass_defect, net.reactants, net.stoich, net.prefactor, net.dens_exp,
                net.set_start, net.sets, net.screen, net.pairs, SCREENING_CODES[self.screening], self.neutrinos)

    def start(self, xmass0: np.ndarray, rho0: np.ndarray, temp0: np.ndarray, dt: float) -> "BurnStart":
        """The step's known parts from its start state (``burn.start_terms``), shared by every
        residual evaluation of the step."""
        active = self.burning_rows(temp0)
        y0 = xmass0 / self.network.a
        _, abar, zbar = self.moments(xmass0[active])
        known, enu_known = np.empty((len(active), xmass0.shape[1])), np.empty(len(active))
        net = self.network
        start_terms(np.ascontiguousarray(rho0[active], dtype=np.float64),
                    np.ascontiguousarray(temp0[active], dtype=np.float64), np.ascontiguousarray(y0[active]),
                    float(dt), self.reaction_theta, self.theta, abar, zbar, net.z, net.reactants, net.stoich, net.prefactor, net.dens_exp,
                    net.set_start, net.sets, net.screen, net.pairs, SCREENING_CODES[self.screening], self.neutrinos,
                    known, enu_known)
        return BurnStart(y0, known, enu_known, abar, zbar, float(dt), active)

    def step(self, start: "BurnStart", rho: np.ndarray, temp: np.ndarray, derivatives: bool = True,
             guess: "BurnStep | None" = None) -> BurnStep:
        """Burn every particle over the step of ``start`` to its end state (rho, T)
        (``burn.py``, weight ``theta``), with dS/dT, dS/drho where ``derivatives`` (else NaN:
        a residual evaluation needs S alone), Newton starting from ``guess``'s composition
        (default the start's); raises FloatingPointError naming the particle where the burn
        does not converge."""
        act = start.active
        n, ns = len(act), start.y0.shape[1]
        y1, out = np.empty((n, ns)), [np.empty(n) for _ in range(4)]
        if not derivatives:
            out[1][:] = out[2][:] = np.nan
        iterations = np.empty(n, np.int64)
        y_guess = start.y0 if guess is None else guess.xmass / self.network.a
        burn_particles(start.known, start.enu_known, np.ascontiguousarray(rho[act], dtype=np.float64),
                       np.ascontiguousarray(temp[act], dtype=np.float64), np.ascontiguousarray(start.y0[act]),
                       np.ascontiguousarray(y_guess[act]), self.reaction_theta, start.dt, self.theta * start.dt,
                       start.abar, start.zbar, *self._args(), bool(derivatives), y1, *out, iterations)
        bad = (iterations < 0) | ~np.isfinite(out[0])
        if np.any(bad):
            i = int(act[np.argmax(bad)])
            raise FloatingPointError(f"nuclear burn did not converge at particle {i} "
                                     f"(rho = {rho[i]:.4g} g/cc, T = {temp[i]:.4g} K, dt = {start.dt:.4g} s)")
        y_all = start.y0.copy()
        y_all[act] = y1
        full = [np.zeros(len(start.y0)) for _ in range(4)]  # the cold particles: no source, no loss
        for f, o in zip(full, out):
            f[act] = o
        return BurnStep(y_all * self.network.a, *full)

    def heating(self, xmass: np.ndarray, rho: np.ndarray, temp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(eps_nuc, eps_nu) per particle (erg/g/s) at its state."""
        n = len(rho)
        _, abar, zbar = self.moments(xmass)
        eps_nuc, eps_nu = np.empty(n), np.empty(n)
        heating_rates(np.ascontiguousarray(rho), np.ascontiguousarray(temp), xmass / self.network.a, abar, zbar,
                      *self._args(), eps_nuc, eps_nu)
        return eps_nuc, eps_nu

    def timestep(self, xmass: np.ndarray, rho: np.ndarray, eos_state) -> float:
        """The largest dt with |dT/dt| dt <= max_dlnT T on every particle, dT/dt = (eps_nuc -
        eps_nu) (dT/du)_rho."""
        act = self.burning_rows(eos_state.temperature)
        if len(act) == 0:
            return float("inf")
        temp = eos_state.temperature[act]
        eps_nuc, eps_nu = self.heating(xmass[act], rho[act], temp)
        tdot = np.abs(eps_nuc - eps_nu) * eos_state.dt_du[act]
        with np.errstate(divide="ignore"):
            return float(np.min(self.max_dlnT * temp / tdot))
