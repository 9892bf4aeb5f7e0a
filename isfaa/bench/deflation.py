"""Two-level deflation of the Newton system on the star's smooth global fields (a measured
design that did not pay: docs/measurements.md, "Deflation on the star's smooth fields").

The coarse space Z holds, for each of ``radial`` cubic B-splines b_k(r) on [0, R] about the
centre of mass, the velocity fields b_k(r) x^a y^b z^c e_i (monomials of degree <= ``degree``
in x / R: degree 1 spans the vector spherical harmonics l <= 1 and the radial and shear
fields of l = 0, 2) and the density and energy fields b_k(r) times the monomials of degree
<= degree - 1; orthonormalised (QR, dependent columns dropped).  The B-splines sum to one,
so Z holds every uniform translation and the homologous radial field exactly.

A-DEF1 (Tang, Nabben, Vuik & Erlangga 2009, J. Sci. Comput. 39, 340; Nicolaides 1987) with
the fine preconditioner M^-1 and the exact A Z (one J v per column):
    P r = Z E^-1 Z^T r + M^-1 (r - A Z E^-1 Z^T r),   E = Z^T A Z,
which needs no J v beyond those of A Z.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.linalg as sla
from scipy.interpolate import BSpline

SPLINE_ORDER = 3


def radial_splines(r: np.ndarray, r_max: float, count: int) -> np.ndarray:
    """(n, count) clamped cubic B-splines on [0, r_max] at the radii r (a partition of unity)."""
    if count < SPLINE_ORDER + 1:
        raise ValueError(f"at least {SPLINE_ORDER + 1} radial splines, got {count}")
    k = SPLINE_ORDER
    knots = np.r_[[0.0] * k, np.linspace(0.0, r_max, count - k + 1), [r_max] * k]
    rr = np.minimum(r, r_max)
    return np.column_stack([BSpline(knots, np.eye(count)[j], k, extrapolate=False)(rr) for j in range(count)])


def monomials(x: np.ndarray, degree: int) -> np.ndarray:
    """(n, m) monomials of the 3D points x of total degree <= ``degree`` (<= 2)."""
    cols = [np.ones(len(x))]
    if degree >= 1:
        cols += [x[:, 0], x[:, 1], x[:, 2]]
    if degree >= 2:
        cols += [x[:, i] * x[:, j] for i in range(3) for j in range(i, 3)]
    if degree > 2:
        raise ValueError(f"monomial degree <= 2, got {degree}")
    return np.column_stack(cols)


def coarse_space(pos: np.ndarray, mass: np.ndarray, radial: int, degree: int, nvar: int = 5) -> np.ndarray:
    """The orthonormal coarse space Z (n nvar, m) of the module docstring, unknowns ordered
    (v_x, v_y, v_z, energy, rho) per particle."""
    n = len(pos)
    x = pos - np.average(pos, axis=0, weights=mass)
    r = np.linalg.norm(x, axis=1)
    r_max = float(r.max()) * (1.0 + 1e-9)
    b = radial_splines(r, r_max, radial)
    vel_fields = monomials(x / r_max, degree)
    scalar_fields = monomials(x / r_max, max(degree - 1, 0))
    cols = []
    for k in range(b.shape[1]):
        for comp, fields in ((0, vel_fields), (1, vel_fields), (2, vel_fields), (3, scalar_fields),
                             (4, scalar_fields)):
            for m in range(fields.shape[1]):
                z = np.zeros((n, nvar))
                z[:, comp] = b[:, k] * fields[:, m]
                cols.append(z.ravel())
    q, upper = np.linalg.qr(np.column_stack(cols))
    diag = np.abs(np.diag(upper))
    return q[:, diag > 1e-10 * diag.max()]


def adef1(z: np.ndarray, az: np.ndarray, fine: Callable[[np.ndarray], np.ndarray]) -> Callable:
    """The A-DEF1 preconditioner r -> Z E^-1 Z^T r + M^-1 (r - A Z E^-1 Z^T r) of the coarse
    space ``z``, its exact image ``az`` = A Z and the fine preconditioner ``fine`` = M^-1."""
    lu = sla.lu_factor(z.T @ az)

    def apply(r: np.ndarray) -> np.ndarray:
        c = sla.lu_solve(lu, z.T @ r)
        return z @ c + fine(r - az @ c)

    return apply
