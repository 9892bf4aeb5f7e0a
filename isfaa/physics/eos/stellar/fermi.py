"""Exact electron-positron gas of arbitrary degeneracy and relativity (table builder).

Generalised Fermi-Dirac integrals (Cox & Giuli 1968 ch. 24; Timmes & Arnett 1999):
  F_k(eta, beta) = int_0^inf x^k sqrt(1 + beta x / 2) / (exp(x - eta) + 1) dx,
eta = mu_kin / kT (chemical potential without rest mass), beta = kT / (m_e c^2).
The pressure of one species is the grand potential
  P(eta, beta) = C beta^(5/2) I,   I = F_{3/2} + beta/2 F_{5/2}
             = int x^(3/2) (1 + beta x/2)^(3/2) / (exp(x - eta) + 1) dx,
  C = (16 pi sqrt 2 / 3) m_e c^2 (m_e c / h)^3,
and positrons have eta+ = -eta - 2/beta.  All other quantities are its derivatives:
n_net = dP/dmu|_T, s = dP/dT|_mu, and the (n, T) Legendre transform gives the
Helmholtz free energy per volume  F(d, T) = mu n - P  (d = rho ye, n = d / m_u), whose
derivatives (F_d = mu / m_u, F_T = -s, ...) feed the Hermite table (as Timmes & Swesty
2000, but per volume rather than per mass, which keeps pair plasma well conditioned).  The energy excludes the rest mass of the net electrons but includes 2 m_e c^2 per
pair, as pynucastro and Helmholtz do:  E = T s - P + mu_kin n_net.

Quadrature: x = t^2 (removes the x^(1/2) branch point), 16-point Gauss-Legendre panels,
5 kT wide around the Fermi edge (poles of the Fermi function lie pi off the real axis), so
each integral is accurate to ~1e-14 relative.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ....units import AMU, C_LIGHT, H_PLANCK, K_BOLTZMANN, M_ELECTRON

MC2 = M_ELECTRON * C_LIGHT**2
_K = 8.0 * math.pi * math.sqrt(2.0) * (M_ELECTRON * C_LIGHT / H_PLANCK) ** 3  # n = K beta^3/2 (F1/2 + beta F3/2)
_C = (2.0 / 3.0) * _K * MC2
_GX, _GW = np.polynomial.legendre.leggauss(16)
_EDGE = 35.0   # bulk ends this many kT below the Fermi edge (1 - g < 1e-15)
_TAIL = 45.0   # integrate to this many kT above it (g < 3e-20)
_PANEL = 5.0


@njit(cache=True, inline="always")
def _node(m, h, i, eta, tspace):
    """Gauss-Legendre node i of the panel centred at m, half-width h: (x, t = sqrt(x),
    weight dx, y = x - eta), with nodes in t (x = t^2) or in y (see ``_panel``)."""
    if tspace:
        t = m + h * _GX[i]
        x = t * t
        return x, t, 2.0 * t * h * _GW[i], x - eta
    y = m + h * _GX[i]
    x = eta + y
    return x, math.sqrt(x), h * _GW[i], y


@njit(cache=True)
def _panel(ta, tb, eta, beta, out, tspace):
    """Accumulate the six edge integrals on the panel t in [ta, tb] (x = t^2), with
    a = x^(3/2) q^(3/2), a' = 3/2 x^(1/2) q^(1/2) (1 + beta x), q = 1 + beta x / 2,
    g = 1/(e^y + 1), y = x - eta, gg = g (1 - g), s = -g ln g - (1-g) ln(1-g):
      J = [a g, a' g, a' gg, a' s, a' gg y, a' gg y^2].
    tspace: nodes in t = sqrt(x) (panels from x = 0); else in y = x - eta (edge panels:
    y and the panel width stay exact far from x = 0)."""
    h = 0.5 * (tb - ta)
    m = 0.5 * (tb + ta)
    for i in range(16):
        x, t, w, y = _node(m, h, i, eta, tspace)
        if y > 0.0:
            e = math.exp(-y)
            g = e / (1.0 + e)
            gm = 1.0 / (1.0 + e)
            ent = math.log1p(e) + y * g
        else:
            e = math.exp(y)
            g = 1.0 / (1.0 + e)
            gm = e / (1.0 + e)
            ent = math.log1p(e) - y * gm
        q = 1.0 + 0.5 * beta * x
        s = math.sqrt(q)
        a = x * t * q * s
        ap = 1.5 * t * s * (1.0 + beta * x)
        gg = g * gm
        out[0] += w * a * g
        out[1] += w * ap * g
        out[2] += w * ap * gg
        out[3] += w * ap * ent
        out[4] += w * ap * gg * y
        out[5] += w * ap * gg * y * y


@njit(cache=True)
def _layout(eta):
    """Quadrature layout for Fermi edge at eta: (bulk end a, first y-panel start, count).

    eta > 40: t-panels on [0, eta - 35] (geometric), y-panels on [-35, 45];
    else: two t-panels on [0, x1 = min(5, top)], y-panels from x1 to top = max(eta, 0) + 45.
    y-panels (no sqrt substitution) thus start >= 5 from the x^(1/2) branch point at 0."""
    top = max(eta, 0.0) + _TAIL
    if eta > _EDGE + _PANEL:
        return eta - _EDGE, -_EDGE, int(math.ceil((_EDGE + _TAIL) / _PANEL))
    x1 = min(_PANEL, top)
    return x1, x1 - eta, int(math.ceil((top - x1) / _PANEL))


@njit(cache=True)
def pressure_integrals(eta, beta):
    """The six integrals J of ``_panel`` over x in [0, inf) for one species."""
    out = np.zeros(6)
    if eta < -700.0:
        return out
    a, y0, npan = _layout(eta)
    t1 = math.sqrt(a)
    if eta > _EDGE + _PANEL:
        _panel(0.0, t1 / 8.0, eta, beta, out, True)
        _panel(t1 / 8.0, t1 / 4.0, eta, beta, out, True)
        _panel(t1 / 4.0, t1 / 2.0, eta, beta, out, True)
        _panel(t1 / 2.0, t1, eta, beta, out, True)
    else:
        _panel(0.0, 0.5 * t1, eta, beta, out, True)
        _panel(0.5 * t1, t1, eta, beta, out, True)
    for k in range(npan):
        _panel(y0 + k * _PANEL, y0 + (k + 1) * _PANEL, eta, beta, out, False)
    return out


@njit(cache=True)
def _net_panel(ta, tb, ea, eb, beta, tspace):
    """int x^(1/2) (1 + beta x) sqrt(1 + beta x/2) [g(x - ea) - g(x - eb)] dx on a panel
    (t = sqrt(x) or y = x - ea nodes as in ``_panel``), the difference taken without
    cancellation when ea ~ eb (pair plasma)."""
    h = 0.5 * (tb - ta)
    m = 0.5 * (tb + ta)
    dl = ea - eb
    acc = 0.0
    for i in range(16):
        x, t, w, y = _node(m, h, i, ea, tspace)
        if y > 0.0:
            e = math.exp(-y)
            ga = e / (1.0 + e)
        else:
            ga = 1.0 / (1.0 + math.exp(y))
        yb = y + dl
        if abs(dl) < 1.0:
            # g(ya) - g(yb) = g(ya) expm1(yb - ya) e^ya / (e^yb + 1)
            if yb > 0.0:
                hh = math.exp(-dl) / (1.0 + math.exp(-yb))
            else:
                hh = math.exp(y) / (math.exp(yb) + 1.0)
            diff = ga * math.expm1(dl) * hh
        else:
            if yb > 0.0:
                e = math.exp(-yb)
                gb = e / (1.0 + e)
            elif yb < -700.0:
                gb = 1.0
            else:
                gb = 1.0 / (1.0 + math.exp(yb))
            diff = ga - gb
        acc += w * t * (1.0 + beta * x) * math.sqrt(1.0 + 0.5 * beta * x) * diff
    return acc


@njit(cache=True)
def net_density(eta, beta):
    """n_- - n_+ (cm^-3) at degeneracy eta and beta = kT / m_e c^2."""
    ep = -eta - 2.0 / beta
    top = max(eta, ep)
    a, y0, npan = _layout(top)
    t1 = math.sqrt(a)
    y0 += top - eta  # y-panels are in x - eta
    acc = 0.0
    if top > _EDGE + _PANEL:
        acc += _net_panel(0.0, t1 / 8.0, eta, ep, beta, True)
        acc += _net_panel(t1 / 8.0, t1 / 4.0, eta, ep, beta, True)
        acc += _net_panel(t1 / 4.0, t1 / 2.0, eta, ep, beta, True)
        acc += _net_panel(t1 / 2.0, t1, eta, ep, beta, True)
    else:
        acc += _net_panel(0.0, 0.5 * t1, eta, ep, beta, True)
        acc += _net_panel(0.5 * t1, t1, eta, ep, beta, True)
    for k in range(npan):
        acc += _net_panel(y0 + k * _PANEL, y0 + (k + 1) * _PANEL, eta, ep, beta, False)
    return _K * beta**1.5 * acc


@njit(cache=True)
def _dn_deta(eta, beta):
    """d n_net / d eta at fixed T (always > 0)."""
    kt = beta * MC2
    i1 = pressure_integrals(eta, beta)
    i2 = pressure_integrals(-eta - 2.0 / beta, beta)
    return _C * beta**2.5 * (i1[2] + i2[2]) / kt  # = kT d2P/dmu2


@njit(cache=True)
def solve_eta(n, temp):
    """Degeneracy parameter eta with n_- - n_+ = n (safeguarded Newton on ln n, bisection)."""
    kt = K_BOLTZMANN * temp
    beta = kt / MC2
    lam = H_PLANCK / math.sqrt(2.0 * math.pi * M_ELECTRON * kt)
    eta_nd = math.log(0.5 * n * lam**3)
    xf = (3.0 * n / (8.0 * math.pi)) ** (1.0 / 3.0) * H_PLANCK / (M_ELECTRON * C_LIGHT)
    eta_dg = (math.sqrt(1.0 + xf * xf) - 1.0) / beta
    eta = eta_dg if eta_nd > 0.0 else eta_nd
    floor = -1.0 / beta  # n_net = 0 there
    if eta <= floor:
        eta = floor + 1.0
    lo, hi = floor, np.inf
    step = 1.0 + 1e-3 * abs(eta)
    r = net_density(eta, beta) - n
    # bracket
    while True:
        if r < 0.0:
            lo = eta
            if hi < np.inf:
                break
            cand = eta + step
        else:
            hi = eta
            if lo > floor or lo == floor:
                break
            cand = eta - step
        step *= 2.0
        if cand <= floor:
            break
        eta = cand
        r = net_density(eta, beta) - n
    if r < 0.0:
        lo = eta
    else:
        hi = eta
    if hi == np.inf:
        hi = eta + 2.0 * step
    for _ in range(200):
        nn = r + n
        new = 0.5 * (lo + hi)
        if nn > 0.0:
            dn = _dn_deta(eta, beta)
            cand = eta - math.log(nn / n) * nn / dn
            if lo < cand < hi:
                new = cand
        if abs(new - eta) <= 1e-15 * max(1.0, abs(eta)) or hi - lo <= 4e-16 * max(1.0, abs(eta)):
            eta = new
            break
        eta = new
        r = net_density(eta, beta) - n
        if r < 0.0:
            lo = eta
        elif r > 0.0:
            hi = eta
        else:
            break
    return eta


@njit(cache=True)
def _species(eta, beta, kt, out, sign):
    """Add one species' P(mu, T) and derivatives to out = [P, P_mu, P_T, P_mumu, P_muT, P_TT];
    sign = -1 for positrons (mu+ = -mu - 2 m_e c^2).  With P = C beta^(5/2) int a g dx and
    the T-independent measure beta^(5/2) dx ~ dE, every derivative acts on g only; after
    integrating by parts (a(0) = 0) the integrands are localised at the Fermi edge, so the
    degenerate limit has no cancellation:
      P_mu = c int a' g / kT,        P_T = c int a' s / T,
      P_mumu = c int a' gg / kT^2,   P_muT = c int a' gg y / (kT T),   P_TT = c int a' gg y^2 / T^2."""
    j = pressure_integrals(eta, beta)
    c = _C * beta**2.5
    temp = kt / K_BOLTZMANN
    out[0] += c * j[0]
    out[1] += sign * c * j[1] / kt
    out[2] += c * j[3] / temp
    out[3] += c * j[2] / (kt * kt)
    out[4] += sign * c * j[4] / (kt * temp)
    out[5] += c * j[5] / (temp * temp)


@njit(cache=True)
def free_energy_derivs(d, temp):
    """(F, F_d, F_T, F_dd, F_dT, F_TT, eta): Helmholtz free energy per volume of the pair
    gas, F = mu n - P, and its derivatives at d = rho ye (g/cm^3), T (K), n = d / m_u:
      F_d = mu / m_u,  F_T = -s,  F_dd = 1 / (m_u^2 P_mumu),  F_dT = -P_muT / (m_u P_mumu),
      F_TT = -(P_TT - P_muT^2 / P_mumu)     (s: entropy per volume; mu without rest mass).
    Per volume, not per mass: F -> -P_pair(T) stays finite as d -> 0 in a pair plasma, so
    P = d F_d - F and dP/dd = d F_dd carry no 1/d cancellation."""
    n = d / AMU
    kt = K_BOLTZMANN * temp
    beta = kt / MC2
    eta = solve_eta(n, temp)
    g = np.zeros(6)
    _species(eta, beta, kt, g, 1.0)
    _species(-eta - 2.0 / beta, beta, kt, g, -1.0)
    p, s, pmm, pmt, ptt = g[0], g[2], g[3], g[4], g[5]
    mu = eta * kt
    out = np.empty(7)
    out[0] = mu * n - p
    out[1] = mu / AMU
    out[2] = -s
    out[3] = 1.0 / (pmm * AMU * AMU)
    out[4] = -pmt / (pmm * AMU)
    out[5] = -(ptt - pmt * pmt / pmm)
    out[6] = eta
    return out


@njit(cache=True, parallel=True)
def free_energy_grid(d, temp):
    """free_energy_derivs on arrays (same shape, flattened) -> (len, 7)."""
    res = np.empty((d.size, 7))
    for k in prange(d.size):
        res[k] = free_energy_derivs(d[k], temp[k])
    return res


def pair_gas_exact(rho, temp, ye):
    """Exact (quadrature) electron-positron P, specific energy e (erg/g) and eta at rho, T.

    Slow (~0.1 ms per state); for tests and table building."""
    rho, temp = np.broadcast_arrays(np.asarray(rho, float), np.asarray(temp, float))
    d = (rho * ye).ravel()
    t = np.ascontiguousarray(temp.ravel())
    r = free_energy_grid(np.ascontiguousarray(d), t)
    f, fd, ft = r[:, 0], r[:, 1], r[:, 2]
    p = d * fd - f
    e = ye * (f - t * ft) / d
    return p.reshape(rho.shape), e.reshape(rho.shape), r[:, 6].reshape(rho.shape)
