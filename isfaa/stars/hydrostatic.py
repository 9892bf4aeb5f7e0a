"""Spherical hydrostatic equilibrium for a barotropic pressure P(rho):

  dm/dr = 4 pi r^2 rho,   drho/dr = -G m rho / (r^2 dP/drho)

integrated outward from a central density rho_c (series start m = 4/3 pi rho_c r^3) to
the surface, where rho falls to ``surface_fraction`` rho_c.  ``model_of_mass`` finds the
rho_c of a given total mass by bracketing in log rho_c.  An isothermal stellar EOS at
fixed T is barotropic, so the same solver builds the warm models.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..units import G_NEWTON

PressureLaw = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]  # rho -> (P, dP/drho)


@dataclass(frozen=True)
class StarModel:
    """Radial profiles of a hydrostatic star (CGS), centre to surface."""

    r: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    pressure: np.ndarray

    @property
    def mass(self) -> float:
        return float(self.m[-1])

    @property
    def radius(self) -> float:
        return float(self.r[-1])

    @property
    def rho_c(self) -> float:
        return float(self.rho[0])

    def radius_of_mass(self, m: np.ndarray) -> np.ndarray:
        """r(m): the radius enclosing mass m (monotone interpolation)."""
        return np.interp(m, self.m, self.r)

    def density_at(self, r: np.ndarray) -> np.ndarray:
        return np.interp(r, self.r, self.rho, right=0.0)

    def gravitational_energy(self) -> float:
        """E_grav = -int G m / r dm (trapezoid on the profile)."""
        integrand = np.where(self.r > 0, G_NEWTON * self.m / np.where(self.r > 0, self.r, 1.0), 0.0)
        return -float(np.trapezoid(integrand, self.m))


def integrate_structure(law: PressureLaw, rho_c: float, surface_fraction: float = 1e-10,
                        g_const: float = G_NEWTON, rtol: float = 1e-10) -> StarModel:
    """Integrate outward from central density ``rho_c`` to rho = surface_fraction rho_c."""
    p_c, dp_c = law(np.array(rho_c))
    # length scale of the core: r0^2 = dP/drho / (G rho_c); start well inside it
    r0 = float(np.sqrt(dp_c / (g_const * rho_c)))
    r_start = 1e-6 * r0
    # series: rho = rho_c (1 - (2 pi G rho_c / 3 dP/drho) r^2)
    rho_start = rho_c * (1.0 - 2.0 * np.pi * g_const * rho_c * r_start**2 / (3.0 * dp_c))
    y0 = [4.0 / 3.0 * np.pi * rho_c * r_start**3, np.log(rho_start)]
    rho_surface = surface_fraction * rho_c

    def rhs(r, y):
        m, lnrho = y
        rho = np.exp(lnrho)
        _, dp = law(np.array(rho))
        return [4.0 * np.pi * r * r * rho, -g_const * m / (r * r * float(dp))]

    def surface(r, y):
        return y[1] - np.log(rho_surface)
    surface.terminal = True

    sol = solve_ivp(rhs, (r_start, 1e4 * r0), y0, events=surface, rtol=rtol, atol=1e-30,
                    dense_output=False, max_step=0.01 * r0)
    if sol.status != 1:
        raise RuntimeError(f"hydrostatic integration from rho_c = {rho_c:.4g} did not reach the surface")
    r = np.concatenate([[0.0], sol.t[:-1], sol.t_events[0]])
    m = np.concatenate([[0.0], sol.y[0, :-1], sol.y_events[0][:, 0]])
    rho = np.exp(np.concatenate([[np.log(rho_c)], sol.y[1, :-1], sol.y_events[0][:, 1]]))
    pressure, _ = law(rho)
    return StarModel(r, m, rho, np.asarray(pressure))


def model_of_mass(law: PressureLaw, mass: float, rho_c_range=(1e5, 1e11), **kw) -> StarModel:
    """The hydrostatic model of total ``mass`` (g); raises ValueError if no central density
    in ``rho_c_range`` reaches it (above the limiting mass of the pressure law)."""
    def excess(log_rho_c):
        return integrate_structure(law, 10.0**log_rho_c, **kw).mass / mass - 1.0
    lo, hi = np.log10(rho_c_range[0]), np.log10(rho_c_range[1])
    f_lo, f_hi = excess(lo), excess(hi)
    if f_lo * f_hi > 0:
        m_lo, m_hi = (1 + f_lo) * mass, (1 + f_hi) * mass
        raise ValueError(f"no hydrostatic model of mass {mass:.5g} g with rho_c in "
                         f"[{rho_c_range[0]:.3g}, {rho_c_range[1]:.3g}] g/cc "
                         f"(masses reachable: {m_lo:.5g} .. {m_hi:.5g} g)")
    log_rho_c = brentq(excess, lo, hi, xtol=1e-12, rtol=1e-12)
    return integrate_structure(law, 10.0**log_rho_c, **kw)


def tabulated_law(law: PressureLaw, rho_lo: float, rho_hi: float, per_decade: int = 100) -> PressureLaw:
    """``law`` sampled once on a log grid and interpolated by a C1 monotone cubic (PCHIP)
    in (ln rho, ln P): dP/drho = (P / rho) dlnP/dlnrho.  A tabulated EOS has kinks in its
    second derivatives that make an adaptive ODE solver crawl; the sampled law is smooth,
    cheap and, at 100 points per decade, within ~1e-7 of the original."""
    from scipy.interpolate import PchipInterpolator

    x = np.linspace(np.log(rho_lo), np.log(rho_hi), int(per_decade * np.log10(rho_hi / rho_lo)) + 1)
    p, _ = law(np.exp(x))
    spline = PchipInterpolator(x, np.log(p), extrapolate=True)
    slope = spline.derivative()

    def sampled(rho):
        lr = np.log(rho)
        pressure = np.exp(spline(lr))
        return pressure, pressure / rho * slope(lr)
    return sampled
