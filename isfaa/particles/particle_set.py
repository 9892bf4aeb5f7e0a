"""Structure-of-arrays particle set and the box it lives in."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Domain:
    """Axis-aligned box [lo, hi] in ``dim`` dimensions, periodic or open per axis.

    For open axes ``lo``/``hi`` are only the nominal extent (used for output
    ``BoxSize``); particles may leave it.
    """

    lo: np.ndarray
    hi: np.ndarray
    periodic: np.ndarray  # bool per axis

    @classmethod
    def open(cls, dim: int, extent: float = 1.0) -> "Domain":
        return cls(np.full(dim, -extent), np.full(dim, extent), np.zeros(dim, bool))

    @classmethod
    def periodic_box(cls, dim: int, lo: float, hi: float) -> "Domain":
        return cls(np.full(dim, float(lo)), np.full(dim, float(hi)), np.ones(dim, bool))

    @property
    def dim(self) -> int:
        return len(self.lo)

    @property
    def size(self) -> np.ndarray:
        return self.hi - self.lo

    def box_lengths(self) -> np.ndarray:
        """Period per axis for the minimum-image convention (0 = not periodic)."""
        return np.where(self.periodic, self.hi - self.lo, 0.0)

    def displacement(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """a - b row by row, by the minimum image on periodic axes."""
        d = a - b
        for k in np.nonzero(self.periodic)[0]:
            period = self.hi[k] - self.lo[k]
            d[:, k] -= period * np.round(d[:, k] / period)
        return d

    def wrap(self, pos: np.ndarray) -> None:
        """Map positions on periodic axes back into [lo, hi) in place."""
        for a in np.nonzero(self.periodic)[0]:
            pos[:, a] = self.lo[a] + np.mod(pos[:, a] - self.lo[a], self.hi[a] - self.lo[a])


@dataclass
class ParticleSet:
    """SPH particles as parallel arrays; row k of every array is one particle.

    ``ids`` are stable labels: reordering (Morton sort) permutes rows, never ids.
    ``alpha`` and ``div_v`` exist only under a viscosity switch (isfaa.physics.terms.
    viscosity_switch): the particle's viscosity coefficient and its last velocity divergence.
    ``ye`` and ``abar`` exist only where the composition varies between particles (e.g.
    accreted matter mixed in); the EOS then reads them instead of its own composition.
    ``xmass`` (N, n_species) exists only where the particles burn (isfaa.physics.burning):
    their mass fractions, from which ``ye`` and ``abar`` follow.
    """

    pos: np.ndarray   # (N, d) position
    vel: np.ndarray   # (N, d) velocity
    mass: np.ndarray  # (N,) mass
    u: np.ndarray     # (N,) specific internal energy
    rho: np.ndarray   # (N,) density
    h: np.ndarray     # (N,) smoothing length (kernel support is 2 h)
    ids: np.ndarray = field(default=None)  # (N,) int64 stable particle id
    alpha: np.ndarray | None = None        # (N,) artificial-viscosity alpha (switch only)
    div_v: np.ndarray | None = None        # (N,) velocity divergence at the last step (switch only)
    ye: np.ndarray | None = None           # (N,) electrons per nucleon (per-particle composition only)
    abar: np.ndarray | None = None         # (N,) mean mass number of the ions (idem)
    xmass: np.ndarray | None = None        # (N, n_species) mass fractions (burning only)

    def __post_init__(self) -> None:
        n = len(self.mass)
        if self.ids is None:
            self.ids = np.arange(n, dtype=np.int64)
        self.pos = np.ascontiguousarray(self.pos, dtype=np.float64).reshape(n, -1)
        self.vel = np.ascontiguousarray(self.vel, dtype=np.float64).reshape(n, -1)
        for name in ("mass", "u", "rho", "h"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.float64))
        self.ids = np.ascontiguousarray(self.ids, dtype=np.int64)
        for name in self.OPTIONAL:
            if getattr(self, name) is not None:
                setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.float64))
        for name in self.fields():
            if len(getattr(self, name)) != n:
                raise ValueError(f"particle array '{name}' has length {len(getattr(self, name))}, expected {n}")
        if self.vel.shape != self.pos.shape:
            raise ValueError(f"velocity shape {self.vel.shape} differs from position shape {self.pos.shape}")

    FIELDS = ("pos", "vel", "mass", "u", "rho", "h", "ids")
    OPTIONAL = ("alpha", "div_v", "ye", "abar", "xmass")

    def fields(self) -> tuple[str, ...]:
        """Names of the per-particle arrays this set holds (the optional ones if present)."""
        return self.FIELDS + tuple(name for name in self.OPTIONAL if getattr(self, name) is not None)

    @property
    def n(self) -> int:
        return len(self.mass)

    @property
    def dim(self) -> int:
        return self.pos.shape[1]

    def permute(self, order: np.ndarray) -> None:
        """Reorder all particle rows in place by the index array ``order``."""
        for name in self.fields():
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))

    def copy(self) -> "ParticleSet":
        return ParticleSet(**{name: getattr(self, name).copy() for name in self.fields()})

    def kinetic_energy(self) -> float:
        return 0.5 * float(np.sum(self.mass * np.sum(self.vel**2, axis=1)))

    def internal_energy(self) -> float:
        return float(np.sum(self.mass * self.u))

    def momentum(self) -> np.ndarray:
        return np.sum(self.mass[:, None] * self.vel, axis=0)
