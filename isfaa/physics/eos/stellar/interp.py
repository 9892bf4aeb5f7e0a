"""Biquintic Hermite interpolation of the pair free energy and the full (rho, T) state.

On a cell [d_i, d_i+1] x [T_j, T_j+1] the interpolant is the tensor product of 1D quintic
Hermite polynomials matching f, f', f'' at both ends (Timmes & Swesty 2000, eqs. 14-17):
  psi0(z) = 1 - 10 z^3 + 15 z^4 - 6 z^5,  psi1(z) = z - 6 z^3 + 8 z^4 - 3 z^5,
  psi2(z) = (z^2 - 3 z^3 + 3 z^4 - z^5) / 2.
It is C^2 across cells, so P = d^2 f_d, e = ye (f - T f_T) and the sound speed are
continuous; every derivative below is the exact derivative of the interpolant, hence
thermodynamically consistent (Maxwell relations hold to round-off).

Totals (per gram, d = rho ye):
  electrons+positrons  P = d^2 f_d,  e = ye (f - T f_T),  s = -ye f_T
  ions (ideal)          P = rho R T,  e = 3/2 R T,  R = k / (abar m_u)
  radiation             P = a T^4 / 3,  e = a T^4 / rho,  s = 4 a T^3 / (3 rho)
Out of the table the edge cell's polynomial is extrapolated (consistent but inaccurate).
"""
from __future__ import annotations

import math

from collections import namedtuple

import numpy as np
from numba import njit, prange

Scratch = namedtuple("Scratch", "wx wy v0 v1 f a b q")


_CHUNK = 512


@njit(cache=True)
def _scratch():
    """Per-chunk work arrays (allocated once per chunk, not per state)."""
    return Scratch(np.empty((4, 6)), np.empty((4, 6)), np.empty(6), np.empty(6),
                   np.empty((4, 4)), np.empty(3), np.empty(3), np.empty(13))


@njit(cache=True)
def _psi(z, w, m):
    """Quintic Hermite basis psi0, psi1, psi2 and their m-th z derivative at z -> w[0:3]."""
    z2 = z * z
    if m == 0:
        w[0] = 1.0 + z2 * z * (-10.0 + z * (15.0 - 6.0 * z))
        w[1] = z + z2 * z * (-6.0 + z * (8.0 - 3.0 * z))
        w[2] = 0.5 * z2 * (1.0 + z * (-3.0 + z * (3.0 - z)))
    elif m == 1:
        w[0] = z2 * (-30.0 + z * (60.0 - 30.0 * z))
        w[1] = 1.0 + z2 * (-18.0 + z * (32.0 - 15.0 * z))
        w[2] = z * (1.0 + z * (-4.5 + z * (6.0 - 2.5 * z)))
    elif m == 2:
        w[0] = z * (-60.0 + z * (180.0 - 120.0 * z))
        w[1] = z * (-36.0 + z * (96.0 - 60.0 * z))
        w[2] = 1.0 + z * (-9.0 + z * (18.0 - 10.0 * z))
    else:
        w[0] = -60.0 + z * (360.0 - 360.0 * z)
        w[1] = -36.0 + z * (192.0 - 180.0 * z)
        w[2] = -9.0 + z * (36.0 - 30.0 * z)


@njit(cache=True)
def _weights(z, delta, mmax, w, a, b):
    """w[m, slot]: weight of nodal datum slot (0: v_lo, 1: v_hi, 2: v'_lo, 3: v'_hi,
    4: v''_lo, 5: v''_hi) in the m-th physical derivative of the interpolant
    (a, b: scratch of length 3)."""
    for m in range(mmax + 1):
        _psi(z, a, m)
        _psi(1.0 - z, b, m)
        sg = 1.0 if m % 2 == 0 else -1.0
        scale = delta ** (-m)
        w[m, 0] = a[0] * scale
        w[m, 1] = sg * b[0] * scale
        w[m, 2] = delta * a[1] * scale
        w[m, 3] = -sg * delta * b[1] * scale
        w[m, 4] = delta * delta * a[2] * scale
        w[m, 5] = sg * delta * delta * b[2] * scale


@njit(cache=True)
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


@njit(cache=True)
def _contract_d(tab, i, j, wx, m, v):
    """v[slot_T] = sum_a wx[m, a] tab[i + a%2, j + b%2, a//2, b//2] for the 6 T slots b."""
    for b in range(6):
        jb = j + (b % 2)
        qb = b // 2
        acc = 0.0
        for a in range(6):
            acc += wx[m, a] * tab[i + (a % 2), jb, a // 2, qb]
        v[b] = acc


@njit(cache=True)
def _dot6(w, l, v):
    return (w[l, 0] * v[0] + w[l, 1] * v[1] + w[l, 2] * v[2] + w[l, 3] * v[3]
            + w[l, 4] * v[4] + w[l, 5] * v[5])


@njit(cache=True)
def _full(tab, gd, gt, rho, temp, ye, rgas, arad, out, sc):
    """out = [P, P_r, P_T, P_rr, P_rT, P_TT, e, e_r, e_T, e_rr, e_rT, e_TT, s_pair+rad]
    (sc: Scratch)."""
    d = rho * ye
    i, zx, dx = _locate(d, gd[0], gd[1], gd[2:])
    j, zy, dy = _locate(temp, gt[0], gt[1], gt[2:])
    wx = sc.wx
    wy = sc.wy
    _weights(zx, dx, 3, wx, sc.a, sc.b)
    _weights(zy, dy, 3, wy, sc.a, sc.b)
    v = sc.v0
    f = sc.f  # f[m, l] = d^m T^l derivative
    for m in range(4):
        _contract_d(tab, i, j, wx, m, v)
        for l in range(4 - m):
            f[m, l] = _dot6(wy, l, v)
    t = temp
    d2 = d * d
    ye2 = ye * ye
    at3 = arad * t * t * t
    # pressure
    out[0] = d2 * f[1, 0] + rho * rgas * t + at3 * t / 3.0
    out[1] = ye * (2.0 * d * f[1, 0] + d2 * f[2, 0]) + rgas * t
    out[2] = d2 * f[1, 1] + rho * rgas + 4.0 * at3 / 3.0
    out[3] = ye2 * (2.0 * f[1, 0] + 4.0 * d * f[2, 0] + d2 * f[3, 0])
    out[4] = ye * (2.0 * d * f[1, 1] + d2 * f[2, 1]) + rgas
    out[5] = d2 * f[1, 2] + 4.0 * arad * t * t
    # specific energy
    out[6] = ye * (f[0, 0] - t * f[0, 1]) + 1.5 * rgas * t + at3 * t / rho
    out[7] = ye2 * (f[1, 0] - t * f[1, 1]) - at3 * t / (rho * rho)
    out[8] = -ye * t * f[0, 2] + 1.5 * rgas + 4.0 * at3 / rho
    out[9] = ye2 * ye * (f[2, 0] - t * f[2, 1]) + 2.0 * at3 * t / (rho * rho * rho)
    out[10] = -ye2 * t * f[1, 2] - 4.0 * at3 / (rho * rho)
    out[11] = -ye * (f[0, 2] + t * f[0, 3]) + 12.0 * arad * t * t / rho
    out[12] = -ye * f[0, 1] + 4.0 * at3 / (3.0 * rho)


@njit(cache=True)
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


@njit(cache=True, parallel=True)
def thermo_kernel(tab, gd, gt, rho, temp, ye, rgas, arad, res):
    """res[:, k] = P, e, s(pair+rad), P_r, P_T, e_r, e_T, gamma1, c_s."""
    for c in prange((rho.size + _CHUNK - 1) // _CHUNK):
      sc = _scratch()
      q = sc.q
      for k in range(c * _CHUNK, min(rho.size, (c + 1) * _CHUNK)):
        _full(tab, gd, gt, rho[k], temp[k], ye, rgas, arad, q, sc)
        c2, _, _ = _sound(q, rho[k])
        res[k, 0] = q[0]
        res[k, 1] = q[6]
        res[k, 2] = q[12]
        res[k, 3] = q[1]
        res[k, 4] = q[2]
        res[k, 5] = q[7]
        res[k, 6] = q[8]
        res[k, 7] = c2 * rho[k] / q[0]
        res[k, 8] = math.sqrt(c2) if c2 > 0.0 else 0.0


@njit(cache=True)
def _node_value(tab, i, j, wx, d, rho, temp, ye, rgas, arad, mode):
    """Energy (mode 0) or pressure (mode 1) at T node j and the fixed d (weights wx)."""
    if mode == 0:
        f0 = 0.0
        f1 = 0.0
        for a in range(6):
            f0 += wx[0, a] * tab[i + (a % 2), j, a // 2, 0]
            f1 += wx[0, a] * tab[i + (a % 2), j, a // 2, 1]
        return ye * (f0 - temp * f1) + 1.5 * rgas * temp + arad * temp**4 / rho
    fd = 0.0
    for a in range(6):
        fd += wx[1, a] * tab[i + (a % 2), j, a // 2, 0]
    return d * d * fd + rho * rgas * temp + arad * temp**4 / 3.0


@njit(cache=True)
def _invert_point(tab, gd, gt, rho, target, ye, rgas, arad, mode, jguess, sc):
    """T with e(rho, T) = target (mode 0) or P(rho, T) = target (mode 1) on the interpolant:
    bisection over the T nodes for the bracketing cell, then bracketed Newton inside it.
    Below the value at the lowest node: T_min; above the highest: T_max."""
    tn = gt[2:]
    nt = tn.size
    d = rho * ye
    i, zx, dx = _locate(d, gd[0], gd[1], gd[2:])
    wx = sc.wx
    _weights(zx, dx, 1, wx, sc.a, sc.b)
    lo = 0
    hi = nt - 1
    if 0 <= jguess < nt - 1:
        if (_node_value(tab, i, jguess, wx, d, rho, tn[jguess], ye, rgas, arad, mode) <= target
                < _node_value(tab, i, jguess + 1, wx, d, rho, tn[jguess + 1], ye, rgas, arad, mode)):
            lo = jguess
            hi = jguess + 1
    if hi - lo > 1:
        if target <= _node_value(tab, i, 0, wx, d, rho, tn[0], ye, rgas, arad, mode):
            return tn[0]
        if target >= _node_value(tab, i, nt - 1, wx, d, rho, tn[nt - 1], ye, rgas, arad, mode):
            return tn[nt - 1]
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if _node_value(tab, i, mid, wx, d, rho, tn[mid], ye, rgas, arad, mode) <= target:
                lo = mid
            else:
                hi = mid
    j = lo
    v0 = sc.v0
    v1 = sc.v1
    _contract_d(tab, i, j, wx, 0, v0)
    _contract_d(tab, i, j, wx, 1, v1)
    dy = tn[j + 1] - tn[j]
    wy = sc.wy
    tj = tn[j]
    ta = tn[j]
    tb = tn[j + 1]
    ya = _node_value(tab, i, j, wx, d, rho, ta, ye, rgas, arad, mode) - target
    yb = _node_value(tab, i, j + 1, wx, d, rho, tb, ye, rgas, arad, mode) - target
    t = ta - ya * (tb - ta) / (yb - ya) if yb != ya else 0.5 * (ta + tb)
    for _ in range(60):
        _weights((t - tj) / dy, dy, 2, wy, sc.a, sc.b)
        if mode == 0:
            f0 = _dot6(wy, 0, v0)
            f1 = _dot6(wy, 1, v0)
            f2 = _dot6(wy, 2, v0)
            y = ye * (f0 - t * f1) + 1.5 * rgas * t + arad * t**4 / rho - target
            dydt = -ye * t * f2 + 1.5 * rgas + 4.0 * arad * t**3 / rho
        else:
            g0 = _dot6(wy, 0, v1)
            g1 = _dot6(wy, 1, v1)
            y = d * d * g0 + rho * rgas * t + arad * t**4 / 3.0 - target
            dydt = d * d * g1 + rho * rgas + 4.0 * arad * t**3 / 3.0
        if y == 0.0:
            break
        if y < 0.0:
            ta = t
        else:
            tb = t
        new = t - y / dydt if dydt > 0.0 else 0.5 * (ta + tb)
        if not (ta < new < tb):
            new = 0.5 * (ta + tb)
        if abs(new - t) <= 1e-14 * t:
            t = new
            break
        t = new
    return t


@njit(cache=True, parallel=True)
def invert_kernel(tab, gd, gt, rho, target, ye, rgas, arad, mode, tguess, out):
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
        out[k] = _invert_point(tab, gd, gt, rho[k], target[k], ye, rgas, arad, mode, jg, sc)


@njit(cache=True, parallel=True)
def state_kernel(tab, gd, gt, rho, u, ye, rgas, arad, tguess, res):
    """res[:, k] = P, c, (dP/drho)_u, (dP/du)_rho, T, (dc/drho)_u, (dc/du)_rho."""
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
        t = _invert_point(tab, gd, gt, r, u[k], ye, rgas, arad, 0, jg, sc)
        _full(tab, gd, gt, r, t, ye, rgas, arad, q, sc)
        c2, c2_r, c2_t = _sound(q, r)
        et = q[8]
        c = math.sqrt(c2) if c2 > 0.0 else 0.0
        res[k, 0] = q[0]
        res[k, 1] = c
        res[k, 2] = q[1] - q[2] * q[7] / et
        res[k, 3] = q[2] / et
        res[k, 4] = t
        if c > 0.0:
            res[k, 5] = 0.5 * (c2_r - c2_t * q[7] / et) / c
            res[k, 6] = 0.5 * c2_t / et / c
        else:
            res[k, 5] = 0.0
            res[k, 6] = 0.0
