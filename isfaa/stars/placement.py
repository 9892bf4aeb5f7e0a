"""Equal-mass particle realisations of a spherical profile: a stretched lattice.

Points of a face-centred cubic lattice are ranked by radius; the k-th (0-based) of N is
moved along its ray to the radius enclosing the mass fraction (k + 1/2)/N of the model,
r_k = r(m = (k + 1/2) M / N) (the stretched-lattice start of Herant 1994, Mem. S. A. It.
65, 1013; also Pakmor et al. 2012).  Every particle carries M / N.
"""
from __future__ import annotations

import numpy as np

from .hydrostatic import StarModel


def fcc_ball(n: int, seed: int = 0) -> np.ndarray:
    """The n points of a unit-spacing fcc lattice nearest its origin, sorted by radius.

    The lattice is shifted by a random sub-cell offset (from ``seed``) so that no point
    sits at the centre and the radius ties of a symmetric ball are broken.
    """
    if n < 1:
        raise ValueError(f"particle count must be >= 1, got {n}")
    # fcc with cubic cell a has 4 points per a^3; radius holding n points, with margin
    a = 1.0
    r_need = (3.0 * n * a**3 / (16.0 * np.pi)) ** (1.0 / 3.0) + 2.0 * a
    k = int(np.ceil(r_need / a)) + 1
    g = np.arange(-k, k + 1, dtype=float) * a
    cube = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    basis = 0.5 * a * np.array([[0, 0, 0], [1, 1, 0], [1, 0, 1], [0, 1, 1]], dtype=float)
    pts = (cube[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    pts += rng.uniform(-0.25, 0.25, size=3) * a
    r = np.sqrt(np.sum(pts**2, axis=1))
    order = np.argsort(r, kind="stable")[:n]
    return pts[order]


def stretched_lattice(model: StarModel, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, 3) in cm, masses (n,)) realising ``model`` with equal masses."""
    pts = fcc_ball(n, seed)
    s = np.sqrt(np.sum(pts**2, axis=1))
    m_target = (np.arange(n) + 0.5) / n * model.mass
    r_new = model.radius_of_mass(m_target)
    pos = pts * (r_new / np.where(s > 0, s, 1.0))[:, None]
    return pos, np.full(n, model.mass / n)
