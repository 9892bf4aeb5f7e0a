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
at max_dlnT = 0.01).  Energy bookkeeping: each step's released energy and neutrino losses
(erg, summed over particles) go into the run's series ``e_nuc`` and ``e_nu``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .burn import burn_particles, heating_rates
from .rates import SCREENING_CODES, Network, load_network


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
class NuclearBurning:
    """The carbon-burning network with screening and thermal neutrino losses (module
    docstring).  ``screening``: chugunov_2007 | screen5 | none; ``max_dlnT``: the largest
    fractional temperature change per step the step control allows."""

    screening: str = "chugunov_2007"
    neutrinos: bool = True
    max_dlnT: float = 0.01
    network: Network = field(default_factory=load_network)
    name: str = "burning"

    def __post_init__(self) -> None:
        if self.screening not in SCREENING_CODES:
            raise ValueError(f"screening must be one of {', '.join(SCREENING_CODES)}, got '{self.screening}'")
        if not 0.0 < self.max_dlnT <= 0.5:
            raise ValueError(f"max_dlnT must be in (0, 0.5], got {self.max_dlnT}")

    @property
    def species(self) -> tuple:
        return self.network.species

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
        if np.any(x < 0) or abs(x.sum() - 1.0) > 1e-6:
            raise CompositionError(f"composition '{spec}': fractions must be >= 0 and sum to 1, got sum {x.sum():.6g}")
        return x / x.sum()

    def moments(self, xmass: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Y_e, abar, zbar) of mass fractions (n, ns): abar = 1/sum X/A, zbar = abar sum X Z/A."""
        y = xmass / self.network.a
        ytot = y.sum(axis=1)
        ye = y @ self.network.z
        return ye, 1.0 / ytot, ye / ytot

    # -- the burn ---------------------------------------------------------------------
    def _args(self):
        net = self.network
        return (net.z, net.a, net.mass_defect, net.reactants, net.stoich, net.prefactor, net.dens_exp,
                net.set_start, net.sets, net.screen, net.pairs, SCREENING_CODES[self.screening], self.neutrinos)

    def step(self, xmass0: np.ndarray, rho: np.ndarray, temp: np.ndarray, dt: float) -> BurnStep:
        """Burn every particle over dt at its end state (rho, T) from X0 (``burn.py``);
        raises FloatingPointError naming the particle where the burn does not converge."""
        n, ns = xmass0.shape
        _, abar, zbar = self.moments(xmass0)
        y1, out = np.empty((n, ns)), [np.empty(n) for _ in range(4)]
        iterations = np.empty(n, np.int64)
        burn_particles(np.ascontiguousarray(rho), np.ascontiguousarray(temp), xmass0 / self.network.a, float(dt),
                       abar, zbar, *self._args(), y1, *out, iterations)
        if np.any(iterations < 0):
            i = int(np.argmin(iterations))
            raise FloatingPointError(f"nuclear burn did not converge at particle {i} "
                                     f"(rho = {rho[i]:.4g} g/cc, T = {temp[i]:.4g} K, dt = {dt:.4g} s)")
        return BurnStep(y1 * self.network.a, *out)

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
        eps_nuc, eps_nu = self.heating(xmass, rho, eos_state.temperature)
        tdot = np.abs(eps_nuc - eps_nu) * eos_state.dt_du
        with np.errstate(divide="ignore"):
            return float(np.min(self.max_dlnT * eos_state.temperature / tdot))
