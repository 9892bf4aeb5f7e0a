"""Coulomb (ion-ion) correction of the stellar EOS: the one-component-plasma liquid.

Mean-ion approximation (as Helmholtz, Timmes & Swesty 2000): one ion species of charge
zbar = ye abar in a uniform electron background, coupling parameter
  Gamma = zbar^(5/3) e^2 / (a_e k T),  a_e = (3 / (4 pi n_e))^(1/3),  n_e = rho ye / m_u,
so Gamma = g rho^(1/3) / T with g = ``coupling_coefficient(ye, abar)``.  The excess free
energy per ion is the fit of Potekhin & Chabrier (2000, PRE 62, 8554, eq. 28) to Monte
Carlo OCP energies, valid for the liquid at all Gamma (Debye-Hueckel -Gamma^(3/2)/sqrt(3)
at Gamma << 1, the Madelung-like A1 Gamma at Gamma >> 1):
  phi = A1 [sqrt(G (A2 + G)) - A2 ln(sqrt(G / A2) + sqrt(1 + G / A2))]
        + 2 A3 [sqrt(G) - atan(sqrt(G))] + B1 [G - B2 ln(1 + G / B2)] + B3 / 2 ln(1 + G^2 / B4),
  w = G dphi/dG = G^(3/2) [A1 / sqrt(A2 + G) + A3 / (1 + G)] + B1 G^2 / (B2 + G) + B3 G^2 / (B4 + G^2),
A3 = -sqrt(3)/2 - A1 / sqrt(A2).  Per gram, with R = k / (abar m_u):
  F = R T phi,  e = R T w,  s = R (w - phi),  P = rho e / 3.
Derivatives follow from D = G d/dG (rho d/drho G = D G / 3, T d/dT G = -D G), so they are
exact derivatives of one free energy (thermodynamically consistent).  Not modelled: the
solid phase (Gamma > ~175; the liquid fit is within 0.5 % of the Coulomb-lattice energy
1.5 - 0.8959 Gamma + 3225 / Gamma^2 from Gamma = 200 on), electron screening (ion-electron
terms) and mixing beyond the mean ion.
"""
from __future__ import annotations

import math

from numba import njit

from ....units import AMU, E_CHARGE, K_BOLTZMANN

A1 = -0.907347
A2 = 0.62849
A3 = -math.sqrt(3.0) / 2.0 - A1 / math.sqrt(A2)
B1 = 0.0045
B2 = 170.0
B3 = -8.4e-5
B4 = 0.0037


def coupling_coefficient(ye, abar):
    """g in Gamma = g rho^(1/3) / T (K cm g^(-1/3)): zbar^(5/3) e^2 (4 pi ye / (3 m_u))^(1/3) / k,
    zbar = ye abar (arrays or floats)."""
    zbar = ye * abar
    return zbar ** (5.0 / 3.0) * E_CHARGE**2 * (4.0 * math.pi * ye / (3.0 * AMU)) ** (1.0 / 3.0) / K_BOLTZMANN


@njit(cache=True, inline="always", error_model="numpy")
def ocp_phi(g):
    """Excess free energy per ion in units of k T (the fit phi(Gamma) above)."""
    sg = math.sqrt(g)  # ln(sqrt(x) + sqrt(1 + x)) = asinh(sqrt(x)); log1p: no round-off at small Gamma
    return (A1 * (math.sqrt(g * (A2 + g)) - A2 * math.asinh(math.sqrt(g / A2)))
            + 2.0 * A3 * (sg - math.atan(sg)) + B1 * (g - B2 * math.log1p(g / B2))
            + 0.5 * B3 * math.log1p(g * g / B4))


@njit(cache=True, inline="always", error_model="numpy")
def ocp_energy(g):
    """(w, D w, D^2 w) at Gamma = g: the excess energy per ion over k T and its
    logarithmic derivatives D = Gamma d/dGamma (each term t = c G^p / (...) as t L, L its
    log-derivative: D t = t L, D^2 t = t (L^2 + D L))."""
    g32 = g * math.sqrt(g)
    g2 = g * g
    t1 = A1 * g32 / math.sqrt(A2 + g)
    l1 = 1.5 - 0.5 * g / (A2 + g)
    dl1 = -0.5 * A2 * g / ((A2 + g) * (A2 + g))
    t2 = A3 * g32 / (1.0 + g)
    l2 = 1.5 - g / (1.0 + g)
    dl2 = -g / ((1.0 + g) * (1.0 + g))
    t3 = B1 * g2 / (B2 + g)
    l3 = 2.0 - g / (B2 + g)
    dl3 = -B2 * g / ((B2 + g) * (B2 + g))
    q = B4 + g2
    t4 = B3 * g2 / q
    l4 = 2.0 - 2.0 * g2 / q
    dl4 = -4.0 * B4 * g2 / (q * q)
    w = t1 + t2 + t3 + t4
    dw = t1 * l1 + t2 * l2 + t3 * l3 + t4 * l4
    d2w = t1 * (l1 * l1 + dl1) + t2 * (l2 * l2 + dl2) + t3 * (l3 * l3 + dl3) + t4 * (l4 * l4 + dl4)
    return w, dw, d2w


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_energy_pressure(rho, temp, gcoef, rgas):
    """(e, e_T, P, P_T) of the Coulomb term: what the T inversions need."""
    w, dw, _ = ocp_energy(gcoef * math.pow(rho, 1.0 / 3.0) / temp)
    e = rgas * temp * w
    e_t = rgas * (w - dw)
    return e, e_t, rho * e / 3.0, rho * e_t / 3.0


@njit(cache=True, inline="always", error_model="numpy")
def add_coulomb(rho, temp, gcoef, rgas, out, order):
    """Add the Coulomb term to out = [P, P_r, P_T, P_rr, P_rT, P_TT, e, e_r, e_T, e_rr,
    e_rT, e_TT, s] (the layout of ``interp._full``; second derivatives for order 3)."""
    g = gcoef * math.pow(rho, 1.0 / 3.0) / temp
    w, dw, d2w = ocp_energy(g)
    rt = rgas * temp
    e = rt * w
    e_r = rt * dw / (3.0 * rho)
    e_t = rgas * (w - dw)
    out[0] += rho * e / 3.0
    out[1] += (e + rho * e_r) / 3.0
    out[2] += rho * e_t / 3.0
    out[6] += e
    out[7] += e_r
    out[8] += e_t
    out[12] += rgas * (w - ocp_phi(g))
    if order == 3:
        e_rr = rt * (d2w / 9.0 - dw / 3.0) / (rho * rho)
        e_rt = rgas * (dw - d2w) / (3.0 * rho)
        e_tt = rgas * (d2w - dw) / temp
        out[3] += (2.0 * e_r + rho * e_rr) / 3.0
        out[4] += (e_t + rho * e_rt) / 3.0
        out[5] += rho * e_tt / 3.0
        out[9] += e_rr
        out[10] += e_rt
        out[11] += e_tt
