"""Ideal gas: P = (gamma - 1) rho u,  c_s^2 = gamma P / rho."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import EOSState

K_BOLTZMANN = 1.380649e-16  # erg/K
M_PROTON = 1.67262192e-24  # g


@dataclass(frozen=True)
class IdealGas:
    """Ideal gas with adiabatic index ``gamma``.

    If ``mean_molecular_weight`` is given the units are CGS and T = (gamma-1) u mu m_p / k_B.
    """

    gamma: float = 5.0 / 3.0
    mean_molecular_weight: float | None = None
    name: str = "ideal_gas"

    def __post_init__(self) -> None:
        if not self.gamma > 1.0:
            raise ValueError(f"ideal gas gamma must be > 1, got {self.gamma}")

    @property
    def temperature_per_energy(self) -> float | None:
        """dT/du = (gamma - 1) mu m_p / k_B (K per erg/g), or None in code units (no mu)."""
        if self.mean_molecular_weight is None:
            return None
        return (self.gamma - 1.0) * self.mean_molecular_weight * M_PROTON / K_BOLTZMANN

    def state(self, rho: np.ndarray, u: np.ndarray) -> EOSState:
        g1 = self.gamma - 1.0
        p = g1 * rho * u
        c = np.sqrt(self.gamma * g1 * np.maximum(u, 0.0))
        temp = dt_du = dt_drho = None
        per_u = self.temperature_per_energy
        if per_u is not None:
            temp, dt_du, dt_drho = per_u * u, np.full(np.shape(u), per_u), np.zeros(np.shape(u))
        dc_du = np.where(u > 0, 0.5 * c / np.where(u > 0, u, 1.0), 0.0)
        return EOSState(p, c, g1 * u, g1 * rho, temp, np.zeros_like(rho), dc_du, dt_du, dt_drho)

    def internal_energy(self, rho: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        return np.asarray(pressure) / ((self.gamma - 1.0) * np.asarray(rho))
