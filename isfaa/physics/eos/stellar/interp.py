"""Biquintic Hermite interpolation of the pair free energy and the full (rho, T) state.

On a cell [d_i, d_i+1] x [T_j, T_j+1] the interpolant is the tensor product of 1D quintic
Hermite polynomials matching f, f', f'' at both ends (Timmes & Swesty 2000, eqs. 14-17):
  psi0(z) = 1 - 10 z^3 + 15 z^4 - 6 z^5,  psi1(z) = z - 6 z^3 + 8 z^4 - 3 z^5,
  psi2(z) = (z^2 - 3 z^3 + 3 z^4 - z^5) / 2.
It is C^2 across cells, so P = d F_d - F, e = (F - T F_T) / rho and the sound speed are
continuous; every derivative below is the exact derivative of the interpolant, hence
thermodynamically consistent (Maxwell relations hold to round-off).

Totals (per gram; d = rho ye; F = pair free energy per volume):
  electrons+positrons  P = d F_d - F,  e = (F - T F_T) / rho,  s = -F_T / rho
  ions (ideal)          P = rho R T,  e = 3/2 R T,  R = k / (abar m_u)
  radiation             P = a T^4 / 3,  e = a T^4 / rho,  s = 4 a T^3 / (3 rho)
  Coulomb (optional)    P = rho e / 3,  e = R T w(Gamma),  s = R (w - phi)  (``coulomb.py``)
Out of the table the edge cell's polynomial is extrapolated (consistent but inaccurate).
"""
from __future__ import annotations

import math

from collections import namedtuple

import numpy as np
from numba import njit, prange

from ....units import AMU, C_LIGHT, H_PLANCK, K_BOLTZMANN, M_ELECTRON
from .coulomb import add_coulomb, coulomb_energy_pressure

Scratch = namedtuple("Scratch", "wx wy v0 v1 f cm q poly")


_CHUNK = 512
_K_OVER_MU = K_BOLTZMANN / AMU  # for the ideal-gas T estimate of the inversion
# degenerate electrons' thermal energy per gram (Sommerfeld, any relativity): n_e/rho (pi^2/2)
# (kT)^2 E_F / (p_F c)^2, E_F = m_e c^2 sqrt(1 + x^2), x = p_F / (m_e c) = _X_PER_D (rho ye)^(1/3)
_X_PER_D = (3.0 / (8.0 * math.pi * AMU)) ** (1.0 / 3.0) * H_PLANCK / (M_ELECTRON * C_LIGHT)
_SOMMERFELD = 0.5 * math.pi**2 * K_BOLTZMANN**2 / (AMU * M_ELECTRON * C_LIGHT**2)


def _monomials() -> np.ndarray:
    """_MONO[slot, k]: z^k coefficient of the slot basis (psi0(z), psi0(1-z), psi1(z),
    -psi1(1-z), psi2(z), psi2(1-z)); slots 2-5 are later scaled by dT and dT^2."""
    psi = [np.array([1.0, 0, 0, -10, 15, -6]), np.array([0.0, 1, 0, -6, 8, -3]),
           np.array([0.0, 0, 0.5, -1.5, 1.5, -0.5])]
    flip = np.array([1.0, -1.0])  # 1 - z
    rows = []
    for k, sign in ((0, 1.0), (1, -1.0), (2, 1.0)):
        rows.append(psi[k])
        rows.append(sign * _compose(psi[k], flip))
    return np.array([np.pad(r, (0, 6 - r.size)) for r in rows])


def _compose(c, inner):
    """Coefficients of c(inner(z)) for polynomial coefficient arrays (low order first)."""
    from numpy.polynomial import polynomial as P
    out = np.zeros(1)
    power = np.ones(1)
    for ck in c:
        out = P.polyadd(out, ck * power)
        power = P.polymul(power, inner)
    return out


_MONO = _monomials()


@njit(cache=True, error_model="numpy")
def _scratch():
    """Per-chunk work arrays (allocated once per chunk, not per state)."""
    return Scratch(np.empty((4, 6)), np.empty((4, 6)), np.empty(6), np.empty(6),
                   np.empty((4, 4)), np.empty((6, 6)), np.empty(13), np.empty(6))


@njit(cache=True, inline="always", error_model="numpy")
def _psi_all(z, m, out, off, sg, d1, d2, scale):
    """Write the m-th derivative of (psi0, psi1, psi2)(z), times (scale, sg d1 scale,
    d2 scale) -- the slot weights -- to out[off], out[off + 2], out[off + 4]."""
    z2 = z * z
    if m == 0:
        p0 = 1.0 + z2 * z * (-10.0 + z * (15.0 - 6.0 * z))
        p1 = z + z2 * z * (-6.0 + z * (8.0 - 3.0 * z))
        p2 = 0.5 * z2 * (1.0 + z * (-3.0 + z * (3.0 - z)))
    elif m == 1:
        p0 = z2 * (-30.0 + z * (60.0 - 30.0 * z))
        p1 = 1.0 + z2 * (-18.0 + z * (32.0 - 15.0 * z))
        p2 = z * (1.0 + z * (-4.5 + z * (6.0 - 2.5 * z)))
    elif m == 2:
        p0 = z * (-60.0 + z * (180.0 - 120.0 * z))
        p1 = z * (-36.0 + z * (96.0 - 60.0 * z))
        p2 = 1.0 + z * (-9.0 + z * (18.0 - 10.0 * z))
    else:
        p0 = -60.0 + z * (360.0 - 360.0 * z)
        p1 = -36.0 + z * (192.0 - 180.0 * z)
        p2 = -9.0 + z * (36.0 - 30.0 * z)
    out[off] = p0 * scale
    out[off + 2] = sg * d1 * p1 * scale
    out[off + 4] = d2 * p2 * scale


@njit(cache=True, inline="always", error_model="numpy")
def _weights(z, delta, mmax, w):
    """w[m, slot]: weight of nodal datum slot (0: v_lo, 1: v_hi, 2: v'_lo, 3: v'_hi,
    4: v''_lo, 5: v''_hi) in the m-th physical derivative of the interpolant."""
    scale = 1.0
    d2 = delta * delta
    zb = 1.0 - z
    for m in range(mmax + 1):
        sg = 1.0 if m % 2 == 0 else -1.0
        row = w[m]
        _psi_all(z, m, row, 0, 1.0, delta, d2, scale)
        _psi_all(zb, m, row, 1, -1.0, delta, d2, sg * scale)
        scale /= delta


@njit(cache=True, inline="always", error_model="numpy")
def _locate(x, log_lo, inv_dlog, nodes):
    n = nodes.size
    i = int(math.floor((math.log10(x) - log_lo) * inv_dlog))
    if i < 0:
        i = 0
    elif i > n - 2:
        i = n - 2
    # guard against round-off in the log
    if i > 0 and x < nodes[i]:
        i -= 1
    elif i < n - 2 and x >= nodes[i + 1]:
        i += 1
    delta = nodes[i + 1] - nodes[i]
    return i, (x - nodes[i]) / delta, delta


@njit(cache=True, inline="always", error_model="numpy")
def _gather(tab, i, j, cm):
    """cm[a, b] = tab[i + a%2, j + b%2, a//2, b//2]: the 36 nodal data of cell (i, j)."""
    for a in range(6):
        ia = i + (a % 2)
        pa = a // 2
        for b in range(6):
            cm[a, b] = tab[ia, j + (b % 2), pa, b // 2]


@njit(cache=True, inline="always", error_model="numpy")
def _contract_d(cm, wx, m, v):
    """v[b] = sum_a wx[m, a] cm[a, b] (d-direction contracted, 6 T slots left)."""
    for b in range(6):
        v[b] = (wx[m, 0] * cm[0, b] + wx[m, 1] * cm[1, b] + wx[m, 2] * cm[2, b]
                + wx[m, 3] * cm[3, b] + wx[m, 4] * cm[4, b] + wx[m, 5] * cm[5, b])


@njit(cache=True, inline="always", error_model="numpy")
def _dot6(w, l, v):
    return (w[l, 0] * v[0] + w[l, 1] * v[1] + w[l, 2] * v[2] + w[l, 3] * v[3]
            + w[l, 4] * v[4] + w[l, 5] * v[5])


@njit(cache=True, inline="always", error_model="numpy")
def _full(tab, gd, gt, rho, temp, ye, rgas, arad, gcoef, out, sc, order):
    """out = [P, P_r, P_T, P_rr, P_rT, P_TT, e, e_r, e_T, e_rr, e_rT, e_TT, s_pair+rad]
    (sc: Scratch); order 2 skips the third f derivatives (out[3:6], out[9:12] left unset);
    gcoef > 0 adds the Coulomb term (``coulomb.py``, Gamma = gcoef rho^(1/3) / T)."""
    d = rho * ye
    i, zx, dx = _locate(d, gd[0], gd[1], gd[2:])
    j, zy, dy = _locate(temp, gt[0], gt[1], gt[2:])
    _weights(zx, dx, order, sc.wx)
    _weights(zy, dy, order, sc.wy)
    _gather(tab, i, j, sc.cm)
    _full_cell(rho, temp, ye, rgas, arad, gcoef, out, sc, order)


@njit(cache=True, inline="always", error_model="numpy")
def _full_cell(rho, temp, ye, rgas, arad, gcoef, out, sc, order):
    """_full given the cell data sc.cm and weights sc.wx, sc.wy (up to ``order``)."""
    d = rho * ye
    wx = sc.wx
    wy = sc.wy
    v = sc.v0
    f = sc.f  # f[m, l] = d^m T^l derivative
    cm = sc.cm
    for m in range(order + 1):
        _contract_d(cm, wx, m, v)
        for l in range(order + 1 - m):
            f[m, l] = _dot6(wy, l, v)
    t = temp
    ye2 = ye * ye
    at3 = arad * t * t * t
    # pair gas from F per volume: P = d F_d - F, E = F - T F_T, e = E / rho
    ev = f[0, 0] - t * f[0, 1]
    evd = f[1, 0] - t * f[1, 1]
    r2 = rho * rho
    out[0] = d * f[1, 0] - f[0, 0] + rho * rgas * t + at3 * t / 3.0
    out[1] = ye * d * f[2, 0] + rgas * t
    out[2] = d * f[1, 1] - f[0, 1] + rho * rgas + 4.0 * at3 / 3.0
    out[6] = ev / rho + 1.5 * rgas * t + at3 * t / rho
    out[7] = ye * evd / rho - ev / r2 - at3 * t / r2
    out[8] = -t * f[0, 2] / rho + 1.5 * rgas + 4.0 * at3 / rho
    if order == 3:
        out[3] = ye2 * (f[2, 0] + d * f[3, 0])
        out[4] = ye * d * f[2, 1] + rgas
        out[5] = d * f[1, 2] - f[0, 2] + 4.0 * arad * t * t
        out[9] = (ye2 * (f[2, 0] - t * f[2, 1]) / rho - 2.0 * ye * evd / r2 + 2.0 * ev / (r2 * rho)
                  + 2.0 * at3 * t / (r2 * rho))
        out[10] = -ye * t * f[1, 2] / rho + t * f[0, 2] / r2 - 4.0 * at3 / r2
        out[11] = -(f[0, 2] + t * f[0, 3]) / rho + 12.0 * arad * t * t / rho
    out[12] = -f[0, 1] / rho + 4.0 * at3 / (3.0 * rho)
    if gcoef > 0.0:
        add_coulomb(rho, temp, gcoef, rgas, out, order)


@njit(cache=True, inline="always", error_model="numpy")
def _sound(q, rho):
    """c^2 and its (rho, T) derivatives from q = _full output:
    c^2 = P_r + P_T A / e_T,  A = P / rho^2 - e_r  (adiabatic, Gamma1 P / rho)."""
    p, pr, pt, prr, prt, ptt = q[0], q[1], q[2], q[3], q[4], q[5]
    er, et, err, ert, ett = q[7], q[8], q[9], q[10], q[11]
    a = p / (rho * rho) - er
    a_r = pr / (rho * rho) - 2.0 * p / (rho * rho * rho) - err
    a_t = pt / (rho * rho) - ert
    c2 = pr + pt * a / et
    c2_r = prr + prt * a / et + pt * (a_r * et - a * ert) / (et * et)
    c2_t = prt + ptt * a / et + pt * (a_t * et - a * ett) / (et * et)
    return c2, c2_r, c2_t


@njit(cache=True, parallel=True, error_model="numpy")
def thermo_kernel(tab, gd, gt, rho, temp, ye, rgas, arad, gcoef, s_ion0, res):
    """res[:, k] = P, e, s, P_r, P_T, e_r, e_T, gamma1, c_s; s includes the ideal ions
    s_ion = s_ion0 + R (3/2 ln T - ln rho) (Sackur-Tetrode, s_ion0 from the composition)."""
    for c in prange((rho.size + _CHUNK - 1) // _CHUNK):
      sc = _scratch()
      q = sc.q
      for k in range(c * _CHUNK, min(rho.size, (c + 1) * _CHUNK)):
        _full(tab, gd, gt, rho[k], temp[k], ye, rgas, arad, gcoef, q, sc, 2)
        c2 = q[1] + q[2] * (q[0] / (rho[k] * rho[k]) - q[7]) / q[8]
        res[0, k] = q[0]
        res[1, k] = q[6]
        res[2, k] = q[12] + s_ion0 + rgas * (1.5 * math.log(temp[k]) - math.log(rho[k]))
        res[3, k] = q[1]
        res[4, k] = q[2]
        res[5, k] = q[7]
        res[6, k] = q[8]
        res[7, k] = c2 * rho[k] / q[0]
        res[8, k] = math.sqrt(c2) if c2 > 0.0 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _coulomb_value(rho, temp, gcoef, rgas, mode):
    """(value, d value / dT) of the Coulomb energy (mode 0) or pressure (mode 1)."""
    e, e_t, p, p_t = coulomb_energy_pressure(rho, temp, gcoef, rgas)
    if mode == 0:
        return e, e_t
    return p, p_t


@njit(cache=True, inline="always", error_model="numpy")
def _node_value(tab, i, j, wx, d, rho, temp, ye, rgas, arad, gcoef, mode):
    """Energy (mode 0) or pressure (mode 1) at T node j and the fixed d (weights wx)."""
    f0 = 0.0
    f1 = 0.0
    t2 = temp * temp
    coul = _coulomb_value(rho, temp, gcoef, rgas, mode)[0] if gcoef > 0.0 else 0.0
    if mode == 0:
        for a in range(6):
            f0 += wx[0, a] * tab[i + (a % 2), j, a // 2, 0]
            f1 += wx[0, a] * tab[i + (a % 2), j, a // 2, 1]
        return (f0 - temp * f1) / rho + 1.5 * rgas * temp + arad * t2 * t2 / rho + coul
    for a in range(6):
        f0 += wx[0, a] * tab[i + (a % 2), j, a // 2, 0]
        f1 += wx[1, a] * tab[i + (a % 2), j, a // 2, 0]
    return d * f1 - f0 + rho * rgas * temp + arad * t2 * t2 / 3.0 + coul


@njit(cache=True, inline="always", error_model="numpy")
def _invert_point(tab, gd, gt, rho, target, ye, rgas, arad, gcoef, mode, jguess, sc):
    """T with e(rho, T) = target (mode 0) or P(rho, T) = target (mode 1) on the interpolant:
    galloping search over the T nodes for the bracketing cell, starting from ``jguess`` or
    (jguess < 0) from an estimate of the excess over the T_min value (ions, electrons ideal
    or degenerate, radiation), then bracketed Newton on the cell's quintic from the secant
    across the cell.  The guess picks where the search starts, never the root: Newton from
    the guess itself moved T within its ill-defined band in cold degenerate matter (5e-8)
    and (dP/du)_rho with it (9e-6), so a state would depend on the guess (a resumed run,
    whose first guess differs, would not repeat the uninterrupted one).  Below the value
    at the lowest node: T_min; above the highest: T_max."""
    tn = gt[2:]
    nt = tn.size
    d = rho * ye
    i, zx, dx = _locate(d, gd[0], gd[1], gd[2:])
    wx = sc.wx
    _weights(zx, dx, 3, wx)
    if jguess < 0:
        # the value at T_min (the degenerate floor), then the thermal excess over it as an
        # ideal gas (ions + half the electrons) or radiation: a start within a few cells
        v_min = _node_value(tab, i, 0, wx, d, rho, tn[0], ye, rgas, arad, gcoef, mode)
        if target <= v_min:
            return tn[0], i, -1
        excess = target - v_min
        rtot = rgas + 0.5 * ye * _K_OVER_MU
        if mode == 0:
            t_id = tn[0] + excess / (1.5 * rtot)
            # degenerate electrons hold far less than an ideal gas's share (rtot was 0.65 dex
            # low there): ions + Sommerfeld electrons, 3/2 R T + A T^2 = excess, where consistent
            x2 = (_X_PER_D * _X_PER_D) * (d ** (2.0 / 3.0))
            a_deg = ye * _SOMMERFELD * math.sqrt(1.0 + x2) / x2
            b_ion = 1.5 * rgas
            t_deg = 2.0 * excess / (b_ion + math.sqrt(b_ion * b_ion + 4.0 * a_deg * excess))
            if a_deg * t_deg < 1.5 * ye * _K_OVER_MU:  # below the ideal electrons' 3/2 k T each
                t_id = max(t_deg, tn[0])
            t_rad = math.sqrt(math.sqrt(excess * rho / arad)) if arad > 0.0 else t_id
        else:
            t_id = tn[0] + excess / (rho * rtot)
            t_rad = math.sqrt(math.sqrt(3.0 * excess / arad)) if arad > 0.0 else t_id
        t0 = min(t_id, t_rad)
        jguess = int(math.floor((math.log10(t0) - gt[0]) * gt[1]))
    j0 = min(max(jguess, 0), nt - 2)
    if _node_value(tab, i, j0, wx, d, rho, tn[j0], ye, rgas, arad, gcoef, mode) <= target:
        lo = j0
        hi = j0 + 1
        step = 1
        while True:
            if _node_value(tab, i, hi, wx, d, rho, tn[hi], ye, rgas, arad, gcoef, mode) > target:
                break
            if hi == nt - 1:
                return tn[nt - 1], i, -1
            lo = hi
            step *= 2
            hi = min(lo + step, nt - 1)
    else:
        hi = j0
        lo = j0 - 1
        step = 1
        while True:
            if lo < 0:
                return tn[0], i, -1
            if _node_value(tab, i, lo, wx, d, rho, tn[lo], ye, rgas, arad, gcoef, mode) <= target:
                break
            hi = lo
            step *= 2
            lo = max(hi - step, 0) if hi > 0 else -1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _node_value(tab, i, mid, wx, d, rho, tn[mid], ye, rgas, arad, gcoef, mode) <= target:
            lo = mid
        else:
            hi = mid
    j = lo
    v = sc.v0
    cm = sc.cm
    _gather(tab, i, j, cm)
    _contract_d(cm, wx, 0, v)  # F(d, T) slots
    if mode == 1:
        v1 = sc.v1
        _contract_d(cm, wx, 1, v1)  # F_d(d, T) slots
        for b in range(6):
            v[b] = d * v1[b] - v[b]  # P_pair = d F_d - F
    tj = tn[j]
    dy = tn[j + 1] - tj
    # the target as a quintic in z = (T - T_j) / dT: monomial coefficients c of F (or P_pair)
    c = sc.q
    for k in range(6):
        c[k] = 0.0
    for b in range(6):
        vb = v[b] * (1.0 if b < 2 else (dy if b < 4 else dy * dy))
        for k in range(6):
            c[k] += _MONO[b, k] * vb
    poly = sc.poly
    tau = tj / dy
    t2 = tj * tj
    if mode == 0:
        # e = (F - (tau + z) dF/dz) / rho + 3/2 R (T_j + dT z) + a (T_j + dT z)^4 / rho
        for k in range(6):
            nxt = c[k + 1] if k < 5 else 0.0
            poly[k] = ((1.0 - k) * c[k] - tau * (k + 1) * nxt) / rho
        poly[0] += 1.5 * rgas * tj
        poly[1] += 1.5 * rgas * dy
        rad = arad / rho
    else:
        # P = (d F_d - F) + rho R (T_j + dT z) + a (T_j + dT z)^4 / 3
        for k in range(6):
            poly[k] = c[k]
        poly[0] += rho * rgas * tj
        poly[1] += rho * rgas * dy
        rad = arad / 3.0
    poly[0] += rad * t2 * t2 - target
    poly[1] += rad * 4.0 * t2 * tj * dy
    poly[2] += rad * 6.0 * t2 * dy * dy
    poly[3] += rad * 4.0 * tj * dy * dy * dy
    poly[4] += rad * dy * dy * dy * dy
    za = 0.0
    zb = 1.0
    ya = poly[0]
    yb = poly[0] + poly[1] + poly[2] + poly[3] + poly[4] + poly[5]
    if gcoef > 0.0:  # the Coulomb term is not a polynomial in z: added where evaluated
        ya += _coulomb_value(rho, tj, gcoef, rgas, mode)[0]
        yb += _coulomb_value(rho, tj + dy, gcoef, rgas, mode)[0]
    z = -ya / (yb - ya) if yb != ya else 0.5
    scale = 1e-14 * abs(target)
    for _ in range(60):
        y = poly[0] + z * (poly[1] + z * (poly[2] + z * (poly[3] + z * (poly[4] + z * poly[5]))))
        dydz = poly[1] + z * (2.0 * poly[2] + z * (3.0 * poly[3] + z * (4.0 * poly[4] + z * 5.0 * poly[5])))
        if gcoef > 0.0:
            vc, vc_t = _coulomb_value(rho, tj + dy * z, gcoef, rgas, mode)
            y += vc
            dydz += dy * vc_t
        if abs(y) <= scale:
            break  # residual at round-off (degenerate matter: u barely depends on T)
        if y < 0.0:
            za = z
        else:
            zb = z
        new = z - y / dydz if dydz > 0.0 else 0.5 * (za + zb)
        if not (za < new < zb):
            new = 0.5 * (za + zb)
        if abs(new - z) * dy <= 1e-14 * (tj + dy * z):
            z = new
            break
        z = new
    return tj + dy * z, i, j


@njit(cache=True, parallel=True, error_model="numpy")
def invert_kernel(tab, gd, gt, rho, target, ye, rgas, arad, gcoef, mode, tguess, out):
    """Vectorised _invert_point; tguess <= 0 means no guess."""
    lt0 = gt[0]
    inv = gt[1]
    nt = gt.size - 2
    for c in prange((rho.size + _CHUNK - 1) // _CHUNK):
      sc = _scratch()
      for k in range(c * _CHUNK, min(rho.size, (c + 1) * _CHUNK)):
        jg = -1
        if tguess[k] > 0.0:
            jg = int(math.floor((math.log10(tguess[k]) - lt0) * inv))
            if jg > nt - 2:
                jg = -1
        out[k] = _invert_point(tab, gd, gt, rho[k], target[k], ye, rgas, arad, gcoef, mode, jg, sc)[0]


@njit(cache=True, parallel=True, error_model="numpy")
def state_kernel(tab, gd, gt, rho, u, ye, rgas, arad, gcoef, tguess, res):
    """res[:, k] = P, c, (dP/drho)_u, (dP/du)_rho, T, (dc/drho)_u, (dc/du)_rho, (dT/du)_rho,
    (dT/drho)_u (rows
    contiguous: res[c] is one field); ``ye``, ``rgas`` = k/(abar m_u) and ``gcoef`` (the
    Coulomb coupling coefficient, 0: no Coulomb term) per state."""
    lt0 = gt[0]
    inv = gt[1]
    nt = gt.size - 2
    for ch in prange((rho.size + _CHUNK - 1) // _CHUNK):
      sc = _scratch()
      q = sc.q
      for k in range(ch * _CHUNK, min(rho.size, (ch + 1) * _CHUNK)):
        jg = -1
        if tguess[k] > 0.0:
            jg = int(math.floor((math.log10(tguess[k]) - lt0) * inv))
            if jg > nt - 2:
                jg = -1
        r = rho[k]
        yk = ye[k]
        rk = rgas[k]
        gk = gcoef[k]
        t, i, j = _invert_point(tab, gd, gt, r, u[k], yk, rk, arad, gk, 0, jg, sc)
        if j < 0:
            _full(tab, gd, gt, r, t, yk, rk, arad, gk, q, sc, 3)
        else:  # reuse the inversion's cell data and d weights
            tj = gt[2 + j]
            dy = gt[3 + j] - tj
            _weights((t - tj) / dy, dy, 3, sc.wy)
            _full_cell(r, t, yk, rk, arad, gk, q, sc, 3)
        c2, c2_r, c2_t = _sound(q, r)
        et = q[8]
        c = math.sqrt(c2) if c2 > 0.0 else 0.0
        res[0, k] = q[0]
        res[1, k] = c
        res[2, k] = q[1] - q[2] * q[7] / et
        res[3, k] = q[2] / et
        res[4, k] = t
        if c > 0.0:
            res[5, k] = 0.5 * (c2_r - c2_t * q[7] / et) / c
            res[6, k] = 0.5 * c2_t / et / c
        else:
            res[5, k] = 0.0
            res[6, k] = 0.0
        res[7, k] = 1.0 / et
        res[8, k] = -q[7] / et
