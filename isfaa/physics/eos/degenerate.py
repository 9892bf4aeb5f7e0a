"""Cold degenerate electrons plus ideal-gas ions: the cheap white-dwarf EOS.

  P = P_e(rho) + (gamma - 1) rho (u - u_e(rho)),   u_e, P_e: T = 0 Chandrasekhar gas,
  T = (gamma - 1) (u - u_e) abar m_u / k_B            (ions only carry heat),
  (dP/drho)_u = P_e' + (gamma - 1)(u - u_e) - (gamma - 1) P_e / rho   (u_e' = P_e / rho^2),
  (dP/du)_rho = (gamma - 1) rho,   c^2 = P_e' + gamma (gamma - 1)(u - u_e).
Exact at T = 0 and in the ion-dominated limit; it misses the thermal electrons and
radiation that the stellar EOS has (a scene chooses which it pays for).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .cold_electrons import ColdElectronGas, cold_energy_derivatives
from ...units import AMU, K_BOLTZMANN
from .base import EOSState


@dataclass(frozen=True)
class DegenerateIdeal:
    """T = 0 electrons of molecular weight ``mu_e`` and ideal ions of mass number ``abar``."""

    mu_e: float = 2.0
    abar: float = 13.714
    gamma: float = 5.0 / 3.0
    name: str = "degenerate_ideal"

    def __post_init__(self) -> None:
        if not (self.mu_e > 0 and self.abar > 0 and self.gamma > 1):
            raise ValueError(f"degenerate_ideal EOS needs mu_e > 0, abar > 0, gamma > 1; got "
                             f"{self.mu_e}, {self.abar}, {self.gamma}")

    @property
    def electrons(self) -> ColdElectronGas:
        return ColdElectronGas(self.mu_e)

    def thermal_energy(self, temperature) -> np.ndarray:
        """Ion energy per gram at temperature T: k T / ((gamma - 1) abar m_u)."""
        return K_BOLTZMANN * np.asarray(temperature) / ((self.gamma - 1.0) * self.abar * AMU)

    def cold_energy(self, rho, ye=None, abar=None):
        """(u_c, du_c/drho, d^2u_c/drho^2) of the T = 0 electrons (``ye``: 1 / mu_e per state;
        the ions carry no cold energy, ``abar`` is not needed)."""
        return cold_energy_derivatives(rho, self.mu_e if ye is None else 1.0 / np.asarray(ye))

    def energy(self, rho, temperature) -> np.ndarray:
        """Specific internal energy at (rho, T)."""
        return self.electrons.energy(rho) + self.thermal_energy(temperature)

    def isothermal_pressure(self, rho, temperature):
        """(P, dP/drho) at fixed T, for hydrostatic models."""
        p_e, dp_e = self.electrons.pressure(rho)
        k = K_BOLTZMANN * temperature / (self.abar * AMU)
        return p_e + np.asarray(rho) * k, dp_e + k

    def state(self, rho: np.ndarray, u: np.ndarray) -> EOSState:
        g1 = self.gamma - 1.0
        p_e, dp_e = self.electrons.pressure(rho)
        u_th = np.maximum(u - self.electrons.energy(rho), 0.0)
        p = p_e + g1 * rho * u_th
        dp_drho = dp_e + g1 * u_th - g1 * p_e / rho
        dp_du = g1 * rho
        c2 = dp_e + self.gamma * g1 * u_th
        c = np.sqrt(c2)
        temp = g1 * u_th * self.abar * AMU / K_BOLTZMANN
        # dc2/drho|_u = P_e'' + gamma g1 (-P_e / rho^2);  P_e'' from dP/drho = 8A x^5/(3 rho s)
        x = self.electrons.fermi_momentum(rho)
        s2 = 1.0 + x * x
        # d ln(dP_e/drho)/d ln rho = (5 - x^2/s2)/3 - 1
        d2p_e = dp_e / rho * ((5.0 - x * x / s2) / 3.0 - 1.0)
        dc_drho = (d2p_e - self.gamma * g1 * p_e / rho**2) / (2.0 * c)
        dc_du = self.gamma * g1 / (2.0 * c)
        # T = g1 abar m_u (u - u_e(rho)) / k where u exceeds the cold energy (du_e/drho = P_e/rho^2)
        dt_du = np.where(u_th > 0.0, g1 * self.abar * AMU / K_BOLTZMANN, 0.0)
        return EOSState(p, c, dp_drho, dp_du, temp, dc_drho, dc_du, dt_du, -dt_du * p_e / rho**2)

    def internal_energy(self, rho: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        p_e, _ = self.electrons.pressure(rho)
        return self.electrons.energy(rho) + (np.asarray(pressure) - p_e) / ((self.gamma - 1.0) * rho)
