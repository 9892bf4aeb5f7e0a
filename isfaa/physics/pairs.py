"""Per-pair kernel-gradient factors, computed once per rate evaluation.

For entry (i, j) of the CSR pair list:
  grad_own[e] = (dW/dr)/r at (r_ij, h_i),   grad_nbr[e] = (dW/dr)/r at (r_ij, h_j),
so grad_i W(r_ij, h_i) = grad_own[e] * r_ij, and per particle the grad-h factor

  Omega_i = 1 - (dh_i/drho_i) sum_j m_j dW(r_ij, h_i)/dh_i = 1 + h_i/(d rho_i) sum_j m_j dW_ij/dh_i

(self term included), for h = eta (m/rho)^(1/d).  dW/dh = -sigma/h^(d+1) [d f(q) + q f'(q)].
The terms use the gather form of Springel & Hernquist (2002, MNRAS 333, 649) for
continuity and pressure, and the pair average (grad_own + grad_nbr)/2 for viscosity;
every pair force stays antisymmetric.
"""
import numba as nb
import numpy as np

from ..kernels.shapes import shape_df_over_q, shape_dg, shape_f
from ..neighbours.geometry import separation


@nb.njit(cache=True, parallel=True)
def gradient_factors(pos, mass, rho, h, offsets, indices, periods, kind, sigma, grad_h):
    """(grad_own, grad_nbr, omega): per entry of the pair list (0 beyond the support),
    and the grad-h factor per particle (1 when ``grad_h`` is False)."""
    n, dim = pos.shape
    own = np.empty(indices.size)
    nbr = np.empty(indices.size)
    omega = np.empty(n)
    coef = np.empty(n)  # sigma / h^(d+2) once per particle, not once per pair
    for i in nb.prange(n):
        coef[i] = sigma / h[i] ** (dim + 2)
    for i in nb.prange(n):
        dx = np.empty(dim)
        hi = h[i]
        ci = coef[i]
        dw_dh = -mass[i] * dim * shape_f(kind, dim, 0.0)  # self term, times h^(d+1)/sigma
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            hj = h[j]
            q = r / hi
            dfq = shape_df_over_q(kind, dim, q)
            own[e] = ci * dfq
            nbr[e] = coef[j] * shape_df_over_q(kind, dim, r / hj)
            dw_dh -= mass[j] * (dim * shape_f(kind, dim, q) + q * q * dfq)
        omega[i] = 1.0 + hi / (dim * rho[i]) * sigma / hi ** (dim + 1) * dw_dh if grad_h else 1.0
    return own, nbr, omega


@nb.njit(cache=True, parallel=True)
def omega_derivatives(pos, mass, rho, h, omega, offsets, indices, periods, kind, sigma, h_from_rho):
    """(dOmega_i/drho_i per particle, dOmega_i/dr_j per pair entry (i, j)) for the Jacobian.

    Omega_i = 1 + C_i Q_i, C_i = h_i/(d rho_i), Q_i = sum_j m_j dW(r_ij, h_i)/dh (self included).
    With W = sigma h^-d f(q), F = d f + q f', F' = (d+1) f' + q f'' (f' = q g, f'' = g + q g'):
      dW/dh = -sigma h^-(d+1) F,  d2W/dh2 = sigma h^-(d+2) [(d+1) F + q F'],
      dOmega_i/dr_j = C_i m_j sigma h_i^-(d+2) F'(q) r_ij/r   (dOmega_i/dr_i = -sum_j of it),
      dOmega_i/drho_i = -(Omega_i - 1)/rho_i  [+ -(Omega_i - 1)/(d rho_i) + C_i dQ_i/dh dh/drho
                        with dh/drho = -h/(d rho), when h = eta (m/rho)^(1/d) (``h_from_rho``)]."""
    n, dim = pos.shape
    dom_drho = np.empty(n)
    dom_dr = np.zeros((indices.size, dim))
    for i in nb.prange(n):
        dx = np.empty(dim)
        hi = h[i]
        c = hi / (dim * rho[i])
        c2 = sigma / hi ** (dim + 2)
        dq_dh = mass[i] * c2 * (dim + 1) * dim * shape_f(kind, dim, 0.0)  # self term
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            r = np.sqrt(separation(pos, i, j, periods, dx))
            q = r / hi
            g = shape_df_over_q(kind, dim, q)
            dg = shape_dg(kind, dim, q)
            big_f = dim * shape_f(kind, dim, q) + q * q * g
            big_fp = (dim + 2) * q * g + q * q * dg
            dq_dh += mass[j] * c2 * ((dim + 1) * big_f + q * big_fp)
            if r > 0:
                k = c * mass[j] * c2 * big_fp / r
                for a in range(dim):
                    dom_dr[e, a] = k * dx[a]
        d = -(omega[i] - 1.0) / rho[i]
        if h_from_rho:
            d += -(omega[i] - 1.0) / (dim * rho[i]) + c * dq_dh * (-hi / (dim * rho[i]))
        dom_drho[i] = d
    return dom_drho, dom_dr
