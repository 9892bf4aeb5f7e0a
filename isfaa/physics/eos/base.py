"""EOS interface and state object."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


class EOSRangeError(ValueError):
    """A state outside the EOS's domain (density off its table, non-finite input).
    Bad input when it comes from the user; during a run the integrators and the runner
    treat it as a numerical instability (line-search rejection, run status 'unstable')."""


@dataclass
class EOSState:
    """Thermodynamic state per particle.

    ``temperature`` is None where the EOS defines none (code-unit ideal gas).
    Derivatives: ``dp_drho`` = (dP/drho)_u, ``dp_du`` = (dP/du)_rho, and where T is defined
    ``dt_du`` = (dT/du)_rho = 1/c_v and ``dt_drho`` = (dT/drho)_u (what heat conduction's
    Newton blocks need, ``physics/terms/conduction.py``).
    """

    pressure: np.ndarray
    sound_speed: np.ndarray
    dp_drho: np.ndarray
    dp_du: np.ndarray
    temperature: np.ndarray | None = None
    dc_drho: np.ndarray | None = None
    dc_du: np.ndarray | None = None
    dt_du: np.ndarray | None = None
    dt_drho: np.ndarray | None = None

    def permuted(self, order: np.ndarray) -> "EOSState":
        """The same states with particles reordered by ``order``."""
        return EOSState(*(None if f is None else f[order] for f in
                          (self.pressure, self.sound_speed, self.dp_drho, self.dp_du,
                           self.temperature, self.dc_drho, self.dc_du, self.dt_du, self.dt_drho)))


class EOS(Protocol):
    name: str

    def state(self, rho: np.ndarray, u: np.ndarray) -> EOSState: ...

    def internal_energy(self, rho: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """Specific internal energy giving ``pressure`` at ``rho`` (for initial conditions)."""
        ...
