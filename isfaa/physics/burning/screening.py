"""Plasma screening of thermonuclear rates: ln f of the enhancement factor f, with exact
derivatives, for a pair of nuclei (Z1, A1) + (Z2, A2) in a fully ionised plasma.

Two prescriptions, numba ports of pynucastro 3.2 (``pynucastro/screening/screen.py``,
BSD-3-Clause, (c) the pynucastro developers; Smith Clark et al. 2023, ApJS 269, 7), which
return ln f as these do (rate_screened = f * rate):

- ``chugunov_2007``: the fit of Chugunov, DeWitt & Yakovlev (2007, PRD 76, 025028), eqs.
  2, 3, 19, 21, extended to mixtures as in Yakovlev et al. (2006, A&A 449, 611), eq. 10:
  Z^2 -> Z1 Z2, n_i -> n_e / zt^3 with zt = (Z1^1/3 + Z2^1/3)/2, m_i -> 2 mu12 m_u.
      T_p = (hbar/k) e sqrt(4 pi Z1 Z2 n_i / m_i),  t = T/T_p (smoothly clipped to >= 0.1),
      Gamma = e^2 (4 pi n_e/3)^1/3 Z1 Z2 / (zt k T)  (smoothly capped at 600),
      zeta = (4 / (3 pi^2 t^2))^1/3,
      Gamma~ = Gamma / (1 + 0.022 zeta + (0.41 - 0.6/Gamma) zeta^2 + (0.06 + 2.2/Gamma) zeta^3)^1/3,
      ln f = max(0, Gamma~^3/2 [A1/sqrt(A2 + Gamma~) + A3/(1 + Gamma~)]
                    + B1 Gamma~^2/(B2 + Gamma~) + B3 Gamma~^2/(B4 + Gamma~^2)).
  It reads only T and n_e.
- ``screen5``: Timmes' screen5 (Wallace, Woosley & Weaver 1982, ApJ 258, 696, appendix):
  weak screening of Graboske et al. (1973, ApJ 181, 457), ln f = Z1 Z2 0.188 sqrt(rho
  ytot (z2bar + zbar) / T6^3); strong screening of Alastuey & Jancovici (1978, ApJ 226,
  1034) with the plasma parameters of Itoh et al. (1979, ApJ 234, 1079); a linear blend in
  Gamma_eff between 0.3 and 0.8; 3 Gamma/tau capped at 1.6; ln f >= 0.  It reads T, rho,
  ytot, zbar and z2bar (pynucastro's ``PlasmaState.aa``, ``qlam0z``, ``taufac``); abar = 1/ytot
  is not needed separately.

Derivatives are analytic (forward-mode chain rule through the same expressions, including
``smooth_clip``'s half-cosine), so they are exact to round-off wherever the function is
differentiable: 0 where a clip holds a quantity constant (max(ln f, 0), t = 0.1,
Gamma = 600, 3 Gamma/tau = 1.6), one-sided at screen5's regime edges (Gamma_eff = 0.3, 0.8).
(The final max(ln f, 0) is kept as pynucastro has it, but was not seen to clip for Z <= 28,
rho = 1e-6..1e12 g/cc, T = 1e5..3e10 K.)  Cost after compilation: ~0.16 us per call of
either, inside numba, on the project's 2-core machine.

The constants are pynucastro's (``pynucastro.constants``: the exact SI k, h, e through
scipy.constants, and the CODATA 2018 m_u that its screening uses, ``m_u_C18``), copied to
the last digit and combined in the same order, so the values agree with pynucastro to
round-off.
"""
from __future__ import annotations

from ... import _runtime  # noqa: F401  (numba's cache directory, before numba loads)

import numpy as np
from numba import njit

# pynucastro.constants (v3.2): k = scipy k / erg, hbar = h / erg / 2pi, q_e = e * c * 100 / 10
# (statC), m_u_C18 = 1.6605390666e-27 kg * 1e3 (CODATA 2018); repr() of pynucastro's floats.
K_B = 1.3806490000000002e-16      # erg/K
HBAR = 1.0545718176461565e-27     # erg s
Q_E = 4.803204712570263e-10       # esu
M_U = 1.6605390666e-24            # g

SCREENING = ("chugunov_2007", "screen5")
CHUGUNOV_2007 = 0
SCREEN5 = 1

# Itoh et al. 1979 eq. 6 / 3 and eq. 4 prefactors, as pynucastro's PlasmaState forms them
_CO2 = np.cbrt(27 * np.pi**2 * Q_E**4 * M_U / (2 * K_B * HBAR**2)) / 3
_AA_FACTOR = Q_E**2 / (np.cbrt(3 * M_U / (4 * np.pi)) * K_B)
# Chugunov 2009 eq. 6: Gamma_e = _GAMMA_E_FAC n_e^1/3 / T
_GAMMA_E_FAC = Q_E**2 / K_B * np.cbrt(4 * np.pi / 3)


def screening_code(name: str) -> int:
    """The integer code of a screening prescription (its index in ``SCREENING``)."""
    try:
        return SCREENING.index(name)
    except ValueError:
        raise ValueError(f"unknown screening {name!r}; allowed: {', '.join(SCREENING)}") from None


@njit(cache=True)
def plasma_moments(Y, Z):
    """(abar, zbar, z2bar, ytot, ye) of molar abundances Y (mol/g) with charges Z, as
    pynucastro's PlasmaState: ytot = sum Y, abar = 1/ytot, zbar = sum Z Y / ytot,
    z2bar = sum Z^2 Y / ytot, and ye = sum Z Y.  (abar = sum A Y / sum Y when sum A Y =
    sum X = 1, which pynucastro assumes; the masses A are therefore not needed.)"""
    ytot = np.sum(Y)
    abar = 1 / ytot
    zy = np.sum(Z * Y)
    zbar = zy / ytot
    z2bar = np.sum(Z**2 * Y) / ytot
    return abar, zbar, z2bar, ytot, zy


@njit(cache=True)
def electron_density(rho, abar, zbar):
    """n_e (cm^-3) = zbar rho / (abar m_u), formed as pynucastro's PlasmaState does."""
    return zbar * (rho / (abar * M_U))


@njit(cache=True)
def smooth_clip(x, limit, start):
    """pynucastro's half-cosine clip and its derivative d/dx: equal to ``limit`` beyond
    ``limit``, to x beyond ``start``, and (1 - f) lower + f upper in between with
    f = (1 - cos(pi (x - min) / (start - limit))) / 2 (C1 at both ends)."""
    if limit < start:
        lower = limit
        upper = x
        dlower = 0.0
        dupper = 1.0
    else:
        lower = x
        upper = limit
        dlower = 1.0
        dupper = 0.0
    lo = min(limit, start)
    if x < lo:
        return lower, dlower
    if x > max(limit, start):
        return upper, dupper
    tmp = np.pi * (x - lo) / (start - limit)
    f = (1 - np.cos(tmp)) / 2
    df = np.sin(tmp) / 2 * np.pi / (start - limit)
    return (1 - f) * lower + f * upper, df * (upper - lower) + (1 - f) * dlower + f * dupper


@njit(cache=True)
def chugunov_2007(temp, n_e, z1, a1, z2, a2):
    """(ln f, d ln f/dT, d ln f/dn_e) of Chugunov, DeWitt & Yakovlev (2007) for the pair
    (z1, a1) + (z2, a2) at temperature ``temp`` (K) and electron density ``n_e`` (cm^-3);
    see the module docstring.  d/dT is at fixed n_e, d/dn_e at fixed T."""
    mu12 = a1 * a2 / (a1 + a2)
    z_factor = z1 * z2
    ztilde = 0.5 * (np.cbrt(z1) + np.cbrt(z2))
    n_i = n_e / ztilde**3
    m_i = 2 * mu12 * M_U
    # plasma temperature, T_p ~ n_e^1/2
    T_p = HBAR / K_B * Q_E * np.sqrt(4 * np.pi * z_factor * n_i / m_i)
    dTp_dn = 0.5 * T_p / n_e

    T_norm0 = temp / T_p
    # fit verified down to T ~ 0.1 T_p: clip smoothly from 0.2 T_p
    T_norm, c = smooth_clip(T_norm0, 0.1, 0.2)
    dtn_dT = c / T_p
    dtn_dn = -c * T_norm0 * 0.5 / n_e

    gamma_e_fac = _GAMMA_E_FAC * np.cbrt(n_e)
    # Yakovlev et al. 2006 eq. 10
    Gamma0 = gamma_e_fac * z1 * z2 / (ztilde * T_norm * T_p)
    dg0_dT = -Gamma0 * dtn_dT / T_norm
    dg0_dn = Gamma0 * (1 / (3 * n_e) - dtn_dn / T_norm - dTp_dn / T_p)
    # fit applicable up to Gamma ~ 600: cap smoothly from 590
    Gamma, c = smooth_clip(Gamma0, 600.0, 590.0)
    dG_dT = c * dg0_dT
    dG_dn = c * dg0_dn

    # Chugunov 2007 eq. 3
    zeta = np.cbrt(4 / (3 * np.pi**2 * T_norm**2))
    dz_dT = -2 / 3 * zeta * dtn_dT / T_norm
    dz_dn = -2 / 3 * zeta * dtn_dn / T_norm

    # Chugunov 2007 eq. 21
    fit_alpha = 0.022
    fit_beta = 0.41 - 0.6 / Gamma
    fit_gamma = 0.06 + 2.2 / Gamma
    poly = 1 + zeta * (fit_alpha + zeta * (fit_beta + fit_gamma * zeta))
    dp_dz = fit_alpha + zeta * (2 * fit_beta + 3 * fit_gamma * zeta)
    dp_dG = zeta**2 * (0.6 - 2.2 * zeta) / Gamma**2
    dp_dT = dp_dz * dz_dT + dp_dG * dG_dT
    dp_dn = dp_dz * dz_dn + dp_dG * dG_dn

    gamtilde = Gamma / np.cbrt(poly)
    dgt_dT = gamtilde * (dG_dT / Gamma - dp_dT / (3 * poly))
    dgt_dn = gamtilde * (dG_dn / Gamma - dp_dn / (3 * poly))

    # fit parameters after Chugunov 2007 eq. 19
    A1 = 2.7822
    A2 = 98.34
    A3 = np.sqrt(3) - A1 / np.sqrt(A2)
    B1 = -1.7476
    B2 = 66.07
    B3 = 1.12
    B4 = 65
    gamtilde2 = gamtilde**2

    # Chugunov 2007 eq. 19
    term1 = 1 / np.sqrt(A2 + gamtilde)
    term2 = 1 / (1 + gamtilde)
    term3 = gamtilde**2 / (B2 + gamtilde)
    term4 = gamtilde2 / (B4 + gamtilde2)
    h = gamtilde**(3 / 2) * (A1 * term1 + A3 * term2) + B1 * term3 + B3 * term4
    if h <= 0.0:  # pynucastro's max(h, 0) (a NaN passes through)
        return 0.0, 0.0, 0.0
    sq = np.sqrt(gamtilde)
    dh_dgt = (1.5 * sq * (A1 * term1 + A3 * term2)
              - gamtilde * sq * (0.5 * A1 * term1**3 + A3 * term2**2)
              + B1 * gamtilde * (gamtilde + 2 * B2) / (B2 + gamtilde)**2
              + 2 * B3 * B4 * gamtilde / (B4 + gamtilde2)**2)
    return h, dh_dgt * dgt_dT, dh_dgt * dgt_dn


@njit(cache=True)
def screen5(temp, rho, zbar, z2bar, ytot, z1, a1, z2, a2):
    """(ln f, d ln f/dT, d ln f/drho) of Timmes' screen5 for the pair (z1, a1) + (z2, a2)
    at ``temp`` (K), ``rho`` (g/cm^3), with the plasma moments zbar, z2bar, ytot of
    ``plasma_moments`` held fixed; see the module docstring."""
    # pynucastro's PlasmaState (Graboske 1973 eq. 19; Itoh 1979 eqs. 4, 6)
    rr = rho * ytot
    pp = np.sqrt(rr / temp * (z2bar + zbar))
    qlam0z = 1.88e8 / temp * pp                  # ~ rho^1/2 T^-3/2
    taufac = _CO2 / np.cbrt(temp)                # ~ T^-1/3
    xni = np.cbrt(rr * zbar)
    aa = _AA_FACTOR / temp * xni                 # ~ rho^1/3 T^-1
    # pynucastro's ScreenFactors
    zs13 = np.cbrt(z1 + z2)
    zhat = (z1 + z2)**(5 / 3) - z1**(5 / 3) - z2**(5 / 3)
    zhat2 = (z1 + z2)**(5 / 12) - z1**(5 / 12) - z2**(5 / 12)
    lzav = (5 / 3) * np.log(z1 * z2 / (z1 + z2))
    aznut = np.cbrt(z1**2 * z2**2 * a1 * a2 / (a1 + a2))

    # derivatives are carried as d/dlnT (suffix _t) and d/dlnrho (suffix _r)
    fact = np.cbrt(2)
    gamefx = 0.3e0  # lower gamma limit for intermediate screening
    gamefs = 0.8e0  # upper gamma limit for intermediate screening
    bb = z1 * z2
    gamp = aa
    lgamp_t, lgamp_r = -1.0, 1 / 3   # d ln gamp
    # Wallace 1982 eq. A13
    qq = fact * bb / zs13
    gamef = qq * gamp
    lgamef_t, lgamef_r = lgamp_t, lgamp_r
    # Itoh 1979 eq. 6 / 3
    tau12 = taufac * aznut
    ltau_t = -1 / 3
    alph12 = gamef / tau12
    dalph_t = alph12 * (lgamef_t - ltau_t)
    dalph_r = alph12 * lgamef_r
    # 3 Gamma/tau capped at 1.6 (Alastuey & Jancovici 1978, introduction)
    if alph12 > 1.6:
        alph12 = 1.6e0
        dalph_t, dalph_r = 0.0, 0.0
        gamef = 1.6e0 * tau12
        lgamef_t, lgamef_r = ltau_t, 0.0
        gamp = gamef * zs13 / (fact * bb)
        lgamp_t, lgamp_r = ltau_t, 0.0

    # weak screening, Graboske 1973 eq. 19, Wallace 1982 eq. A14
    h12w = bb * qlam0z
    h12w_t, h12w_r = -1.5 * h12w, 0.5 * h12w
    h12, h12_t, h12_r = h12w, h12w_t, h12w_r

    if gamef > gamefx:
        gamp14 = gamp**0.25
        # Wallace 1982 eq. A9 (Alastuey & Jancovici 1978 eq. 25)
        cc = (0.896434e0 * gamp * zhat +
              -3.44740e0 * gamp14 * zhat2 +
              -0.5551e0 * (np.log(gamp) + lzav) +
              -2.996e0)
        dcc = 0.896434e0 * gamp * zhat - 0.25 * 3.44740e0 * gamp14 * zhat2 - 0.5551e0
        cc_t, cc_r = dcc * lgamp_t, dcc * lgamp_r
        a3 = alph12 * alph12 * alph12
        da3 = 3 * alph12 * alph12
        a3_t, a3_r = da3 * dalph_t, da3 * dalph_r
        # Alastuey & Jancovici 1978 eq. 28
        qq = 0.014e0 + 0.0128e0 * alph12
        rr = (5.0 / 32.0) - alph12 * qq
        drr = -(qq + 0.0128e0 * alph12)
        ss = tau12 * rr
        ss_t = ss * ltau_t + tau12 * drr * dalph_t
        ss_r = tau12 * drr * dalph_r
        # Alastuey & Jancovici 1978 eq. 31
        tt = -0.0098e0 + 0.0048e0 * alph12
        uu = 0.0055e0 + alph12 * tt
        duu = tt + 0.0048e0 * alph12
        vv = gamef * alph12 * uu
        dvv = gamef * (uu + alph12 * duu)
        vv_t = vv * lgamef_t + dvv * dalph_t
        vv_r = vv * lgamef_r + dvv * dalph_r
        # strong screening, exponent of Alastuey & Jancovici 1978 eq. 32
        h12 = cc - a3 * (ss + vv)
        h12_t = cc_t - a3_t * (ss + vv) - a3 * (ss_t + vv_t)
        h12_r = cc_r - a3_r * (ss + vv) - a3 * (ss_r + vv_r)
        # quantum correction, Alastuey & Jancovici 1978 eq. 34, bounded by 0.77
        rr = 1.0 - 0.0562e0 * a3
        xlgfac = max(0.77, rr)
        h12 += np.log(xlgfac)
        if rr > 0.77:
            h12_t -= 0.0562e0 * a3_t / rr
            h12_r -= 0.0562e0 * a3_r / rr
        # intermediate regime: linear blend in gamef of weak and strong
        if gamef <= gamefs:
            dgamma = 1.0e0 / (gamefs - gamefx)
            rr = dgamma * (gamefs - gamef)
            ss = dgamma * (gamef - gamefx)
            dss_t = dgamma * gamef * lgamef_t
            dss_r = dgamma * gamef * lgamef_r
            h12_t = h12w_t * rr + h12_t * ss + (h12 - h12w) * dss_t
            h12_r = h12w_r * rr + h12_r * ss + (h12 - h12w) * dss_r
            h12 = h12w * rr + h12 * ss

    if h12 <= 0.0:  # pynucastro's max(h12, 0), avoiding the pycnonuclear regime
        return 0.0, 0.0, 0.0
    return h12, h12_t / temp, h12_r / rho


@njit(cache=True)
def screen_pair(code, temp, rho, abar, zbar, z2bar, ytot, z1, a1, z2, a2):
    """(ln f, d ln f/dT, d ln f/drho) of prescription ``code`` (``screening_code``) at fixed
    composition, n_e = zbar rho / (abar m_u) for chugunov_2007 (so d/drho = n_e/rho d/dn_e)."""
    if code == CHUGUNOV_2007:
        n_e = electron_density(rho, abar, zbar)
        lnf, d_t, d_n = chugunov_2007(temp, n_e, z1, a1, z2, a2)
        return lnf, d_t, d_n * n_e / rho
    if code == SCREEN5:
        return screen5(temp, rho, zbar, z2bar, ytot, z1, a1, z2, a2)
    raise ValueError("unknown screening code; allowed: 0 (chugunov_2007), 1 (screen5)")
