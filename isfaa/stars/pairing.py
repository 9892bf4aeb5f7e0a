"""Particle pairing: each particle's nearest-neighbour separation in units of its h.

The cubic spline's gradient peaks at q = r/h = 2/3, so two particles closer than that repel
the less the closer they get; with many neighbours (eta = 1.2: ~58 in 3D) a relaxed star
pairs up, and each pair then counts as one particle (the pairing instability: Dehnen & Aly
2012, MNRAS 425, 1068; Price 2012, J. Comput. Phys. 231, 759).  Wendland kernels are free
of it.  A regular fcc lattice at eta = 1.2 has q_nn = 2^(1/6) / 1.2 = 0.94 everywhere.
Measured on the relaxed white dwarfs (relax_tol = 5e-6): cubic spline, n = 1e4, median q_nn
0.43 with 9 % of the particles below 0.2; n = 2000, 0.28 and 25 %; Wendland C2, n = 2000
(relax_tol 1e-4), 0.79 and none below 0.64 (its 1 % quantile).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

PAIRED_Q = 1.0 / 3.0  # a nearest neighbour closer than h/3: half a lattice spacing or less


def nearest_neighbour_q(pos: np.ndarray, h: np.ndarray) -> np.ndarray:
    """q_nn,i = min_j |x_i - x_j| / h_i (open boundaries)."""
    if len(pos) < 2:
        return np.full(len(pos), np.inf)
    dist, _ = cKDTree(pos).query(pos, k=2)
    return dist[:, 1] / h


def pairing_summary(pos: np.ndarray, h: np.ndarray) -> dict[str, float]:
    """Median q_nn and the fraction of particles with q_nn < PAIRED_Q."""
    q = nearest_neighbour_q(pos, h)
    return {"nn_q_median": float(np.median(q)), "paired_fraction": float(np.mean(q < PAIRED_Q))}
