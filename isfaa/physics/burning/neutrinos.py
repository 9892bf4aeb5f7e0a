"""Thermal neutrino losses: the analytic fits of Itoh et al. (1996, ApJS 102, 411), as sneut5.

A numba port of pynucastro's ``neutrino_cooling/sneut5_mod.py`` (pynucastro 3.2,
BSD-3-Clause, (c) the pynucastro developers; notice below), itself a port of F. X. Timmes'
Fortran ``sneut5`` (cococubed.com).  The same constants, operation order and branches, so the loss equals
pynucastro's to round-off.  Loss per gram (erg/g/s, positive = energy lost)

  snu = (Q_pair + Q_plas + Q_phot + Q_brem + Q_reco) / rho,

each Q (erg/cm^3/s) an Itoh fit in T, rho, ye = zbar/abar (and zbar, abar):
- pair   e+ e- -> nu nubar:          eqs. 2.5-2.8 (fit switches at T9 = 10);
- plasma gamma_pl -> nu nubar:       eqs. 4.1, 4.5-4.11 (f_xy = 1 outside |x| <= 0.7, y >= 0);
- photo  e gamma -> e nu nubar:      eqs. 3.2-3.8, table 2 (coefficients switch at T = 1e8, 1e9;
  clipped at 0);
- bremsstrahlung e (Z,A) -> ... nu nubar: weakly degenerate eqs. 5.1-5.9 for T > 0.3 T_F,
  else the liquid-metal fit eqs. 5.16-5.26 with C12 parameters (sneut5 has no separate
  crystal formulas: below 0.3 T_F it uses this one liquid branch everywhere);
- recombination e(continuum) -> e(bound) nu nubar: eqs. 6.5-6.14, table 12, for electron
  degeneracy -20 <= nu <= 10 (else 0); nu from the inverse Fermi integral F_1/2 of
  Antia (1993, ApJS 84, 101, table 8; max error 4.2e-9).
Below T = 1e7 K the loss is 0 (sneut5's cut-off: a jump to 0, copied from pynucastro and
Timmes, as is their derivative there).  Several fits also jump at their own switches, as in
the source (measured for C/O): photo at T = 1e8 (0.5-5 %), pair at T9 = 10 (3-5 %),
bremsstrahlung at T = 0.3 T_F (factor 2-4), recombination to 0 beyond nu = 10.  The
derivatives below are those of the branch taken and do not see these jumps.

Derivatives by complex-step differentiation (Squire & Trapp 1998, SIAM Rev. 40, 110): the
fit ``_sneut5`` is written generically, runs on complex128 rho or T, branches on real parts
(``x.real``, no ``min``/``max``/``abs`` of complex), and df/dx = Im f(x + i h) / h with
h = 1e-20 x.  That is exact to round-off (no subtraction, error ~h^2 f'''/f'), not a
finite difference; it is the derivative of the branch taken.  Numba specialises the fit per
argument type, so in the T-step only T-dependent terms are complex and in the rho-step only
rho-dependent ones (the photo trigonometry stays real in the latter, the liquid-metal one
in the former).  Cost: two complex evaluations per call, ~2.3 us with both derivatives
against ~0.5 us for the value alone (measured, 1e5 calls, one core).  The value is the real
part of the T-step: equal to the real evaluation to 3e-15 (bitwise at most points; complex
log10 differs in the last bit).
"""
# The fit code below is derived from pynucastro, whose licence requires this notice:
#
# Copyright (c) 2026, pynucastro developers
# All rights reserved.
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are
# met:
#
# 1. Redistributions of source code must retain the above copyright
# notice, this list of conditions and the following disclaimer.
#
# 2. Redistributions in binary form must reproduce the above copyright
# notice, this list of conditions and the following disclaimer in the
# documentation and/or other materials provided with the distribution.
#
# 3. Neither the name of the copyright holder nor the names of its
# contributors may be used to endorse or promote products derived from
# this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS
# "AS IS" AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT
# LIMITED TO, THE IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR
# A PARTICULAR PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT
# HOLDER OR CONTRIBUTORS BE LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL,
# SPECIAL, EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT
# LIMITED TO, PROCUREMENT OF SUBSTITUTE GOODS OR SERVICES; LOSS OF USE,
# DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER CAUSED AND ON ANY
# THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT
# (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE
# OF THIS SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.

from __future__ import annotations

import numpy as np
from numba import njit

from ... import _runtime  # noqa: F401  (numba's cache before any jit function)

_FAC1 = 5.0 * np.pi / 3.0
_FAC2 = 10.0 * np.pi
_FAC3 = np.pi / 5.0
_ONETH = 1.0 / 3.0
_TWOTH = 2.0 / 3.0
_CON1 = 1.0 / 5.9302e0
_SIXTH = 1.0 / 6.0

# sin^2(theta_Weinberg) = 0.2319, 3 neutrino flavours; cv, ca: vector and axial couplings
_THETA = 0.2319
_XNUFAM = 3.0
_CV = 0.5 + 2.0 * _THETA
_CVP = 1.0 - _CV
_CA = 0.5
_CAP = 1.0 - _CA
_TFAC1 = _CV * _CV + _CA * _CA + (_XNUFAM - 1.0) * (_CVP * _CVP + _CAP * _CAP)
_TFAC2 = _CV * _CV - _CA * _CA + (_XNUFAM - 1.0) * (_CVP * _CVP - _CAP * _CAP)
_TFAC3 = _TFAC2 / _TFAC1
_TFAC4 = 0.5 * _TFAC1
_TFAC5 = 0.5e0 * _TFAC2
_TFAC6 = _CV * _CV + 1.5e0 * _CA * _CA + (_XNUFAM - 1.0) * (_CVP * _CVP + 1.5 * _CAP * _CAP)

T_MIN = 1.0e7
"""Below this temperature (K) the loss is 0 (sneut5's cut-off)."""

_H_REL = 1.0e-20  # complex step relative to x: truncation ~h^2 (none), no underflow above ~1e-288

# bits of the branch code ``_sneut5`` returns (which fit pieces were taken; tests use it to
# keep finite differences off branch switches)
BR_COLD = 1        # T < 1e7: everything 0
BR_PAIR_T9 = 2     # pair: T9 < 10 coefficients
BR_PLAS_FXY1 = 4   # plasma: f_xy = 1 (|x| > 0.7 or y < 0)
BR_PLAS_CNEG = 8   # plasma: min(0, y - 1.6 + 1.25 x) took the negative argument
BR_PHOT_LO = 16    # photo: T < 1e8
BR_PHOT_MID = 32   # photo: 1e8 <= T < 1e9
BR_PHOT_CLIP = 64  # photo: clipped at 0
BR_BREM_WEAK = 128  # bremsstrahlung: weakly degenerate (T > 0.3 T_F), else liquid metal
BR_FERMI_LO = 256  # inverse F_1/2: argument < 4 expansion
BR_RECO_NEG = 512  # recombination: -20 <= nu < 0
BR_RECO_POS = 1024  # recombination: 0 <= nu <= 10


@njit(cache=True, inline="always", error_model="numpy")
def _ifermi12(f):
    """Inverse Fermi-Dirac integral of order 1/2 (Antia 1993, table 8, eqs. 4, 6; pynucastro's
    Horner loops unrolled in the same order).  Returns (value, f < 4)."""
    if f.real < 4.0:
        rn = f + 3.818838129486e1
        rn = rn * f + 6.610132843877e2
        rn = rn * f + 5.702479099336e3
        rn = rn * f + 1.999266880833e4
        den = -1.670718177489e0
        den = den * f + 9.130355392717e1
        den = den * f + -2.014785161019e3
        den = den * f + 1.771804140488e4
        return np.log(f * rn / den), True
    an = 0.5
    ff = 1.0 / f ** (1.0 / (1.0 + an))
    rn = ff + -3.930805454272e-1
    rn = rn * ff + -1.285579118012e0
    rn = rn * ff + 4.997559426872e-1
    rn = rn * ff + -4.262314235106e-1
    rn = rn * ff + 7.187946804945e-2
    rn = rn * ff + -1.277060388085e-2
    den = -6.067091689181e-2
    den = den * ff + -1.145531476975e0
    den = den * ff + 4.077841975923e-1
    den = den * ff + -3.299466243260e-1
    den = den * ff + 5.485432756838e-2
    den = den * ff + -9.745794806288e-3
    return rn / (den * ff), False


@njit(cache=True, error_model="numpy")
def _sneut5(rho, temp, abar, zbar):
    """(pair, plasma, photo, brem, reco) losses in erg/g/s and the branch code (BR_* bits).
    Generic: rho or temp may be complex128 (branches on real parts)."""
    if temp.real < T_MIN:
        return 0.0, 0.0, 0.0, 0.0, 0.0, BR_COLD
    code = 0

    deni = 1.0 / rho
    tempi = 1.0 / temp
    abari = 1.0 / abar
    ye = zbar * abari

    t9 = temp * 1.0e-9
    xl = t9 * _CON1
    xlp5 = np.sqrt(xl)
    xl2 = xl * xl
    xl3 = xl2 * xl
    xl4 = xl3 * xl
    xl5 = xl4 * xl
    xl6 = xl5 * xl
    xl7 = xl6 * xl
    xl8 = xl7 * xl
    xl9 = xl8 * xl
    xlm1 = 1.0 / xl
    xlm2 = xlm1 * xlm1
    xlm3 = xlm1 * xlm2

    rm = rho * ye
    rmi = 1.0 / rm

    a0 = rm * 1.0e-9
    a1 = a0**_ONETH
    zeta = a1 * xlm1
    zeta2 = zeta * zeta
    zeta3 = zeta2 * zeta

    # ---- pair: eqs. 2.5-2.8
    gl = 1.0 - 13.04 * xl2 + 133.5 * xl4 + 1534.0 * xl6 + 918.6 * xl8
    a1 = 6.002e19 + 2.084e20 * zeta + 1.872e21 * zeta2
    if t9.real < 10.0:
        code |= BR_PAIR_T9
        b1 = np.exp(-5.5924 * zeta)
        xnum = a1 * b1
        a1 = 9.383e-1 * xlm1 - 4.141e-1 * xlm2 + 5.829e-2 * xlm3
    else:
        b1 = np.exp(-4.9924 * zeta)
        xnum = a1 * b1
        a1 = 1.2383 * xlm1 - 8.141e-1 * xlm2
    xden = zeta3 + a1
    a1 = 1.0 / xden
    fpair = xnum * a1

    a1 = 10.7480 * xl2 + 0.3967 * xlp5 + 1.005
    xnum = 1.0 / a1
    a1 = 7.692e7 * xl3 + 9.715e6 * xlp5
    c = 1.0 / a1
    b1 = 1.0 + rm * c
    xden = b1**-0.3
    qpair = xnum * xden

    a1 = np.exp(-2.0 * xlm1)
    spair = a1 * fpair
    spair = gl * spair
    a1 = _TFAC4 * (1.0 + _TFAC3 * qpair)
    spair = a1 * spair

    # ---- plasma: eqs. 4.1, 4.5-4.11
    a1 = 1.019e-6 * rm
    a2 = a1**_TWOTH
    b1 = np.sqrt(1.0 + a2)
    c00 = 1.0 / (temp * temp * b1)
    gl2 = 1.1095e11 * rm * c00
    gl = np.sqrt(gl2)
    gl12 = np.sqrt(gl)
    gl32 = gl * gl12
    gl72 = gl2 * gl32
    gl6 = gl2 * gl2 * gl2

    ft = 2.4 + 0.6 * gl12 + 0.51 * gl + 1.25 * gl32
    a1 = 8.6 * gl2 + 1.35 * gl72
    b1 = 225.0 - 17.0 * gl + gl2
    c = 1.0 / b1
    fl = a1 * c

    cc = np.log10(2.0 * rm)
    xlnt = np.log10(temp)
    xnum = _SIXTH * (17.5 + cc - 3.0 * xlnt)
    xden = _SIXTH * (-24.5 + cc + 3.0 * xlnt)
    if abs(xnum.real) > 0.7 or xden.real < 0.0:
        code |= BR_PLAS_FXY1
        fxy = 1.0
    else:
        a1 = 0.39 - 1.25 * xnum - 0.35 * np.sin(4.5 * xnum)
        b1 = 0.3 * np.exp(-(4.5 * xnum + 0.9)**2)
        c = xden - 1.6 + 1.25 * xnum
        if c.real < 0.0:   # min(0, c)
            code |= BR_PLAS_CNEG
        else:
            c = 0.0
        d = 0.57 - 0.25 * xnum
        a3 = c / d
        c00 = np.exp(-a3 * a3)
        fxy = 1.05 + (a1 - b1) * c00

    splas = (ft + fl) * fxy
    splas = np.exp(-gl) * splas
    splas = gl6 * splas
    splas = (0.93153 * 3.0e21 * xl9) * splas

    # ---- photo: eqs. 3.2-3.8, table 2
    if temp.real < 1.0e8:
        code |= BR_PHOT_LO
        tau = np.log10(temp * 1.0e-7)
        cc = 0.5654 + tau
        c00, c01, c02, c03, c04, c05, c06 = 1.008e11, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        c10, c11, c12, c13, c14, c15, c16 = (8.156e10, 9.728e8, -3.806e9, -4.384e9, -5.774e9,
                                             -5.249e9, -5.153e9)
        c20, c21, c22, c23, c24, c25, c26 = (1.067e11, -9.782e9, -7.193e9, -6.936e9, -6.893e9,
                                             -7.041e9, -7.193e9)
        dd01, dd02, dd03, dd04, dd05 = 0.0, 0.0, 0.0, 0.0, 0.0
        dd11, dd12, dd13, dd14, dd15 = -1.879e10, -9.667e9, -5.602e9, -3.370e9, -1.825e9
        dd21, dd22, dd23, dd24, dd25 = -2.919e10, -1.185e10, -7.270e9, -4.222e9, -1.560e9
    elif temp.real < 1.0e9:
        code |= BR_PHOT_MID
        tau = np.log10(temp * 1.0e-8)
        cc = 1.5654
        c00, c01, c02, c03, c04, c05, c06 = (9.889e10, -4.524e8, -6.088e6, 4.269e7, 5.172e7,
                                             4.910e7, 4.388e7)
        c10, c11, c12, c13, c14, c15, c16 = (1.813e11, -7.556e9, -3.304e9, -1.031e9, -1.764e9,
                                             -1.851e9, -1.928e9)
        c20, c21, c22, c23, c24, c25, c26 = (9.750e10, 3.484e10, 5.199e9, -1.695e9, -2.865e9,
                                             -3.395e9, -3.418e9)
        dd01, dd02, dd03, dd04, dd05 = -1.135e8, 1.256e8, 5.149e7, 3.436e7, 1.005e7
        dd11, dd12, dd13, dd14, dd15 = 1.652e9, -3.119e9, -1.839e9, -1.458e9, -8.956e8
        dd21, dd22, dd23, dd24, dd25 = -1.548e10, -9.338e9, -5.899e9, -3.035e9, -1.598e9
    else:
        tau = np.log10(t9)
        cc = 1.5654
        c00, c01, c02, c03, c04, c05, c06 = (9.581e10, 4.107e8, 2.305e8, 2.236e8, 1.580e8,
                                             2.165e8, 1.721e8)
        c10, c11, c12, c13, c14, c15, c16 = (1.459e12, 1.314e11, -1.169e11, -1.765e11, -1.867e11,
                                             -1.983e11, -1.896e11)
        c20, c21, c22, c23, c24, c25, c26 = (2.424e11, -3.669e9, -8.691e9, -7.967e9, -7.932e9,
                                             -7.987e9, -8.333e9)
        dd01, dd02, dd03, dd04, dd05 = 4.724e8, 2.976e8, 2.242e8, 7.937e7, 4.859e7
        dd11, dd12, dd13, dd14, dd15 = -7.094e11, -3.697e11, -2.189e11, -1.273e11, -5.705e10
        dd21, dd22, dd23, dd24, dd25 = -2.254e10, -1.551e10, -7.793e9, -4.489e9, -2.185e9

    cos1 = np.cos(_FAC1 * tau)
    cos2 = np.cos(_FAC1 * 2.0 * tau)
    cos3 = np.cos(_FAC1 * 3.0 * tau)
    cos4 = np.cos(_FAC1 * 4.0 * tau)
    cos5 = np.cos(_FAC1 * 5.0 * tau)
    last = np.cos(_FAC2 * tau)
    sin1 = np.sin(_FAC1 * tau)
    sin2 = np.sin(_FAC1 * 2.0 * tau)
    sin3 = np.sin(_FAC1 * 3.0 * tau)
    sin4 = np.sin(_FAC1 * 4.0 * tau)
    sin5 = np.sin(_FAC1 * 5.0 * tau)

    a0 = (0.5 * c00 + c01 * cos1 + dd01 * sin1 + c02 * cos2 + dd02 * sin2
          + c03 * cos3 + dd03 * sin3 + c04 * cos4 + dd04 * sin4
          + c05 * cos5 + dd05 * sin5 + 0.5 * c06 * last)
    a1 = (0.5 * c10 + c11 * cos1 + dd11 * sin1 + c12 * cos2 + dd12 * sin2
          + c13 * cos3 + dd13 * sin3 + c14 * cos4 + dd14 * sin4
          + c15 * cos5 + dd15 * sin5 + 0.5 * c16 * last)
    a2 = (0.5 * c20 + c21 * cos1 + dd21 * sin1 + c22 * cos2 + dd22 * sin2
          + c23 * cos3 + dd23 * sin3 + c24 * cos4 + dd24 * sin4
          + c25 * cos5 + dd25 * sin5 + 0.5 * c26 * last)

    dum = a0 + a1 * zeta + a2 * zeta2
    z = np.exp(-cc * zeta)
    xnum = dum * z
    xden = zeta3 + 6.290e-3 * xlm1 + 7.483e-3 * xlm2 + 3.061e-4 * xlm3
    dum = 1.0 / xden
    fphot = xnum * dum

    a0 = 1.0 + 2.045 * xl
    xnum = 0.666 * a0**-2.066
    dum = 1.875e8 * xl + 1.653e8 * xl2 + 8.499e8 * xl3 - 1.604e8 * xl4
    z = 1.0 / dum
    xden = 1.0 + rm * z
    z = 1.0 / xden
    qphot = xnum * z

    sphot = xl5 * fphot
    sphot = rm * sphot
    a1 = _TFAC4 * (1.0 - _TFAC3 * qphot)
    sphot = a1 * sphot
    if not sphot.real > 0.0:   # max(0, sphot) (as Python's max(0.0, x): 0 also for x = 0, nan)
        code |= BR_PHOT_CLIP
        sphot = 0.0

    # ---- bremsstrahlung: eqs. 4.3, 5.1-5.9 (weak degeneracy) or 5.16-5.26 (liquid metal)
    den6 = rho * 1.0e-6
    t8 = temp * 1.0e-8
    t812 = np.sqrt(t8)
    t832 = t8 * t812
    t82 = t8 * t8
    t83 = t82 * t8
    t85 = t82 * t83
    t86 = t85 * t8
    t8m1 = 1.0 / t8
    t8m2 = t8m1 * t8m1
    t8m3 = t8m2 * t8m1
    t8m5 = t8m3 * t8m2

    tfermi = 5.9302e9 * (np.sqrt(1.0 + 1.018 * (den6 * ye)**_TWOTH) - 1.0)
    if temp.real > 0.3 * tfermi.real:
        code |= BR_BREM_WEAK
        dum = 7.05e6 * t832 + 5.12e4 * t83
        z = 1.0 / dum
        eta = rm * z
        etam1 = 1.0 / eta
        etam2 = etam1 * etam1

        a0 = 23.5 + 6.83e4 * t8m2 + 7.81e8 * t8m5
        xnum = 1.0 / a0
        dum = 1.0 + 1.47 * etam1 + 3.29e-2 * etam2
        c00 = 1.26 * (1.0 + etam1)
        z = 1.0 / dum
        xden = c00 * z
        fbrem = xnum + xden

        a0 = 230.0 + 6.7e5 * t8m2 + 7.66e9 * t8m5
        z = 1.0 + rm * 1.0e-9
        dum = a0 * z
        xnum = 1.0 / dum
        c00 = 7.75e5 * t832 + 247.0 * t8**3.85
        c01 = 4.07 + 0.0240 * t8**1.4
        c02 = 4.59e-5 * t8**-0.110
        z = rho**0.656
        dum = c00 * rmi + c01 + c02 * z
        xden = 1.0 / dum
        gbrem = xnum + xden

        dum = 0.5738 * zbar * ye * t86 * rho
        z = _TFAC4 * fbrem - _TFAC5 * gbrem
        sbrem = dum * z
    else:
        u = _FAC3 * (np.log10(rho) - 3.0)
        cos1 = np.cos(u)
        cos2 = np.cos(2.0 * u)
        cos3 = np.cos(3.0 * u)
        cos4 = np.cos(4.0 * u)
        cos5 = np.cos(5.0 * u)
        sin1 = np.sin(u)
        sin2 = np.sin(2.0 * u)
        sin3 = np.sin(3.0 * u)
        sin4 = np.sin(4.0 * u)

        fb = (0.5 * 0.17946 + 0.00945 * u + 0.34529
              - 0.05821 * cos1 - 0.04969 * sin1 - 0.01089 * cos2 - 0.01584 * sin2
              - 0.01147 * cos3 - 0.00504 * sin3 - 0.00656 * cos4 - 0.00281 * sin4
              - 0.00519 * cos5)
        ft = (0.5 * 0.06781 - 0.02342 * u + 0.24819
              - 0.00944 * cos1 - 0.02213 * sin1 - 0.01289 * cos2 - 0.01136 * sin2
              - 0.00589 * cos3 - 0.00467 * sin3 - 0.00404 * cos4 - 0.00131 * sin4
              - 0.00330 * cos5)
        gb = (0.5 * 0.00766 - 0.01259 * u + 0.07917
              - 0.00710 * cos1 + 0.02300 * sin1 - 0.00028 * cos2 - 0.01078 * sin2
              + 0.00232 * cos3 + 0.00118 * sin3 + 0.00044 * cos4 - 0.00089 * sin4
              + 0.00158 * cos5)
        gt = (-0.5 * 0.00769 - 0.00829 * u + 0.05211
              + 0.00356 * cos1 + 0.01052 * sin1 - 0.00184 * cos2 - 0.00354 * sin2
              + 0.00146 * cos3 - 0.00014 * sin3 + 0.00031 * cos4 - 0.00018 * sin4
              + 0.00069 * cos5)

        dum = 2.275e-1 * zbar * zbar * t8m1 * (den6 * abari)**_ONETH
        gm1 = 1.0 / dum
        gm13 = gm1**_ONETH
        gm23 = gm13 * gm13
        v = -0.05483 - 0.01946 * gm13 + 1.86310 * gm23 - 0.78873 * gm1
        w = -0.06711 + 0.06859 * gm13 + 1.74360 * gm23 - 0.74498 * gm1
        fliq = v * fb + (1.0 - v) * ft
        gliq = w * gb + (1.0 - w) * gt

        dum = 0.5738 * zbar * ye * t86 * rho
        z = _TFAC4 * fliq - _TFAC5 * gliq
        sbrem = dum * z

    # ---- recombination: eq. 6.11 solved for nu, eqs. 6.5, 6.7, 6.13, 6.14, table 12
    xnum = 1.10520e8 * rho * ye / (temp * np.sqrt(temp))
    nu, fermi_lo = _ifermi12(xnum)
    if fermi_lo:
        code |= BR_FERMI_LO
    nu2 = nu * nu
    nu3 = nu2 * nu
    nur = nu.real
    sreco = 0.0
    if -20.0 <= nur <= 10.0:
        if nur < 0.0:
            code |= BR_RECO_NEG
            a1, a2, a3, b, c, d = 1.51e-2, 2.42e-1, 1.21, 3.71e-2, 9.06e-1, 9.28e-1
            f1, f2, f3 = 0.0, 0.0, 0.0
        else:
            code |= BR_RECO_POS
            a1, a2, a3, b, c, d = 1.23e-2, 2.66e-1, 1.30, 1.17e-1, 8.97e-1, 1.77e-1
            f1, f2, f3 = -1.20e-2, 2.29e-2, -1.04e-3
        zeta = 1.579e5 * zbar * zbar * tempi
        c00 = 1.0 / (1.0 + f1 * nu + f2 * nu2 + f3 * nu3)
        dum = zeta * c00
        z = 1.0 / dum
        dd00 = dum**-2.25
        dd01 = dum**-4.55
        c00 = a1 * z + a2 * dd00 + a3 * dd01
        z = np.exp(c * nu)
        dd00 = b * z * (1.0 + d * dum)
        gum = 1.0 + dd00
        z = np.exp(nu)
        a1 = 1.0 / gum
        bigj = c00 * z * a1
        z = np.exp(zeta + nu)
        dum = 1.0 + z
        a1 = 1.0 / dum
        sreco = _TFAC6 * 2.649e-18 * ye * zbar**13.0 * rho * bigj * a1

    return spair * deni, splas * deni, sphot * deni, sbrem * deni, sreco * deni, code


@njit(cache=True, error_model="numpy")
def neutrino_loss(rho, temp, abar, zbar):
    """(snu, dsnu/dT at fixed rho, dsnu/drho at fixed T): the thermal neutrino loss
    (erg/g/s) and its exact derivatives (complex step), abar and zbar held fixed.
    0, 0, 0 below T = 1e7 K."""
    if temp < T_MIN:
        return 0.0, 0.0, 0.0
    ht = _H_REL * temp
    p, l, f, b, r, _ = _sneut5(rho, temp + 1j * ht, abar, zbar)
    s = p + l + f + b + r
    hr = _H_REL * rho
    p, l, f, b, r, _ = _sneut5(rho + 1j * hr, temp, abar, zbar)
    sr = p + l + f + b + r
    return s.real, s.imag / ht, sr.imag / hr


@njit(cache=True, error_model="numpy")
def neutrino_loss_value(rho, temp, abar, zbar):
    """The thermal neutrino loss alone (erg/g/s; real arithmetic, ~5x cheaper than
    ``neutrino_loss`` with its derivatives); 0 below T = 1e7 K."""
    if temp < T_MIN:
        return 0.0
    p, l, f, b, r, _ = _sneut5(rho, temp, abar, zbar)
    return p + l + f + b + r


@njit(cache=True, error_model="numpy")
def _losses_loop(rho, temp, abar, zbar, snu, dt, dr):
    for i in range(rho.size):
        snu[i], dt[i], dr[i] = neutrino_loss(rho[i], temp[i], abar[i], zbar[i])


def _flat_float_arrays(*xs):
    """The broadcast shape and each input as a fresh contiguous 1-d float64 array of it."""
    shape = np.broadcast_shapes(*(np.shape(x) for x in xs))
    return shape, [np.array(np.broadcast_to(x, shape), dtype=np.float64).ravel() for x in xs]


def neutrino_losses(rho, temp, abar, zbar):
    """``neutrino_loss`` over arrays (broadcast together; abar, zbar may be scalars):
    (snu, dsnu_dT, dsnu_drho), each of the broadcast shape."""
    shape, (rho, temp, abar, zbar) = _flat_float_arrays(rho, temp, abar, zbar)
    snu, dt, dr = (np.empty_like(rho) for _ in range(3))
    _losses_loop(rho, temp, abar, zbar, snu, dt, dr)
    return snu.reshape(shape), dt.reshape(shape), dr.reshape(shape)


@njit(cache=True, error_model="numpy")
def _components_loop(rho, temp, abar, zbar, out, code):
    for i in range(rho.size):
        (out[0, i], out[1, i], out[2, i], out[3, i], out[4, i],
         code[i]) = _sneut5(rho[i], temp[i], abar[i], zbar[i])


def neutrino_components(rho, temp, abar, zbar):
    """The five losses (erg/g/s) over arrays, as a dict pair/plasma/photo/brem/reco, and the
    branch code per point ('code', BR_* bits) -- real evaluations, for tests and diagnostics."""
    shape, (rho, temp, abar, zbar) = _flat_float_arrays(rho, temp, abar, zbar)
    out = np.empty((5, rho.size))
    code = np.empty(rho.size, dtype=np.int64)
    _components_loop(rho, temp, abar, zbar, out, code)
    names = ("pair", "plasma", "photo", "brem", "reco")
    res = {k: out[i].reshape(shape) for i, k in enumerate(names)}
    res["code"] = code.reshape(shape)
    return res
