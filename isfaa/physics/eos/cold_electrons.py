"""Zero-temperature electron pressure (Chandrasekhar 1939, ch. X) and its white dwarfs.

With x = p_F / (m_e c) and n_e = rho / (mu_e m_u) = 8 pi x^3 / (3 lambda_C^3),
lambda_C = h / (m_e c):
  P(x) = A [x (2x^2 - 3) sqrt(1 + x^2) + 3 asinh x],   A = pi m_e^4 c^5 / (3 h^3)
  dP/dx = 8 A x^4 / sqrt(1 + x^2),   dx/drho = x / (3 rho),
  E_kin/V = A [8 x^3 (sqrt(1 + x^2) - 1) - x (2x^2 - 3) sqrt(1 + x^2) - 3 asinh x]
(kinetic energy without rest mass; u = E/(V rho) obeys du/drho = P / rho^2).
Reference structures (GUIDE section 4, mu_e = 2): 1.2 Msun -> rho_c 1.18e8 g/cc,
R = 4165 km; M_Ch = 1.4563 Msun.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...units import AMU, C_LIGHT, G_NEWTON, H_PLANCK, M_ELECTRON

_A = np.pi * M_ELECTRON**4 * C_LIGHT**5 / (3.0 * H_PLANCK**3)
_X_PER_NE = (3.0 / (8.0 * np.pi)) ** (1.0 / 3.0) * H_PLANCK / (M_ELECTRON * C_LIGHT)

_X_SERIES = 0.1
# P/A = sum_k c_k x^(5+2k) from integrating dP/dx = 8 x^4 (1 + x^2)^(-1/2) term by term
_P_SERIES = (8.0 / 5.0, -4.0 / 7.0, 1.0 / 3.0, -5.0 / 22.0, 35.0 / 208.0)
_E_SERIES = (12.0 / 5.0, -3.0 / 7.0, 1.0 / 6.0, -15.0 / 176.0, 21.0 / 416.0)


def _poly(y, coeffs):
    out = np.zeros_like(y)
    for c in reversed(coeffs):
        out = out * y + c
    return out


@dataclass(frozen=True)
class ColdElectronGas:
    """Barotropic T = 0 electron pressure for electron molecular weight ``mu_e``."""

    mu_e: float = 2.0

    def fermi_momentum(self, rho):
        """x = p_F / (m_e c) at density rho (g/cm^3)."""
        return _X_PER_NE * (np.asarray(rho) / (self.mu_e * AMU)) ** (1.0 / 3.0)

    def pressure(self, rho):
        """(P, dP/drho) at density rho."""
        rho = np.asarray(rho, dtype=float)
        x = self.fermi_momentum(rho)
        s = np.sqrt(1.0 + x * x)
        p = _A * (x * (2.0 * x * x - 3.0) * s + 3.0 * np.arcsinh(x))
        # small x: the bracket cancels to a series in x^2 (round-off ~1e-16/x^4 otherwise);
        # at the switch x = 0.1 both forms agree to ~1e-11
        p = np.where(x < _X_SERIES, _A * x**5 * _poly(x * x, _P_SERIES), p)
        dp_drho = 8.0 * _A * x**4 / s * x / (3.0 * rho)
        return p, dp_drho

    def energy(self, rho):
        """Specific kinetic energy u(rho) of the electrons (erg/g, rest mass excluded)."""
        rho = np.asarray(rho, dtype=float)
        x = self.fermi_momentum(rho)
        s = np.sqrt(1.0 + x * x)
        e = _A * (8.0 * x**3 * (s - 1.0) - x * (2.0 * x * x - 3.0) * s - 3.0 * np.arcsinh(x))
        e = np.where(x < _X_SERIES, _A * x**5 * _poly(x * x, _E_SERIES), e)  # -> 3/2 P for x << 1
        return e / rho


def cold_energy_derivatives(rho, mu_e):
    """(u_c, du_c/drho, d^2u_c/drho^2) of the T = 0 electron gas at rho (``mu_e`` scalar or per
    state): du_c/drho = P / rho^2 (T = 0 is an adiabat), d^2u_c/drho^2 = P' / rho^2 - 2 P / rho^3."""
    gas = ColdElectronGas(mu_e)
    rho = np.asarray(rho, dtype=float)
    p, dp = gas.pressure(rho)
    return gas.energy(rho), p / rho**2, dp / rho**2 - 2.0 * p / rho**3


LANE_EMDEN_OMEGA3 = 2.01824  # -xi^2 theta'(xi) at the surface of the n = 3 polytrope (Chandrasekhar 1939)


def chandrasekhar_mass(mu_e):
    """Limiting mass (g) of the T = 0 electron gas, Newtonian: the ultra-relativistic limit is the
    n = 3 polytrope P = K rho^(4/3), K = (3/pi)^(1/3) h c / (8 (mu_e m_u)^(4/3)), whose mass is
    M_Ch = 4 pi omega_3 (K / (pi G))^(3/2) = 1.4563 Msun (2 / mu_e)^2 (GUIDE section 4)."""
    k = (3.0 / np.pi) ** (1.0 / 3.0) * H_PLANCK * C_LIGHT / (8.0 * (np.asarray(mu_e) * AMU) ** (4.0 / 3.0))
    return 4.0 * np.pi * LANE_EMDEN_OMEGA3 * (k / (np.pi * G_NEWTON)) ** 1.5
