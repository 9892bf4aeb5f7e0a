"""Surface mass loading: accretion as growth of the outer-layer particle masses.

Over a step dt the mass dM = Mdot_eff dt, Mdot_eff = Mdot x (time-acceleration factor),
is shared among the outermost ``layer_fraction`` of the particles (by radius from the
centre of mass) in proportion to their masses.  Why masses grow rather than particles
arrive: at real rates one particle arrives every ~1000 yr (GUIDE section 4), and new
particles at the surface would need their own h, density and neighbour history.
Consistency with the continuity density (the SPH summation is linear in the masses):
  rho_i <- rho_i + sum_j dm_j W(r_ij, h_i),   h_i = eta (m_i / rho_i)^(1/3);
the accreted matter brings its specific energy u_acc(rho_i) (accreted composition and
temperature) and its composition, mixed by mass (exact for Ye and 1/abar, which are
mass-weighted sums over the nuclides):
  u_i <- (m_i u_i + dm_i u_acc) / (m_i + dm_i),
  Ye_i <- (m_i Ye_i + dm_i Ye_acc) / (m_i + dm_i),  1/abar_i likewise.
The accreted mass fraction of every particle is tracked.  Mass closes exactly:
M(t) = M(0) + Mdot_eff t to round-off.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..kernels.kernel import Kernel
from ..neighbours.cell_list import build_neighbour_list
from ..particles.particle_set import ParticleSet
from ..physics.density import smoothing_length, summation_density


@dataclass(frozen=True)
class SurfaceAccretion:
    rate: float                                     # effective Mdot (g/s), acceleration included
    layer_fraction: float                           # share of particles (outermost) that grow
    accreted_energy: Callable[[np.ndarray], np.ndarray]  # u_acc(rho) at the accreted temperature
    eta: float
    accreted_ye: float | None = None    # composition of the accreted matter; None: the
    accreted_abar: float | None = None  # particles carry no composition of their own

    def layer(self, p: ParticleSet) -> np.ndarray:
        """Indices of the outermost ceil(layer_fraction N) particles."""
        k = max(1, int(np.ceil(self.layer_fraction * p.n)))
        com = np.sum(p.mass[:, None] * p.pos, axis=0) / np.sum(p.mass)
        r2 = np.sum((p.pos - com) ** 2, axis=1)
        return np.argpartition(-r2, k - 1)[:k]

    def apply(self, p: ParticleSet, kernel: Kernel, dt: float, accreted_by_id: np.ndarray) -> float:
        """Add rate*dt to the layer; ``accreted_by_id`` (accreted mass per particle id) is
        updated in place.  Returns the mass added."""
        if dt <= 0 or self.rate == 0:
            return 0.0
        idx = self.layer(p)
        dm = np.zeros(p.n)
        dm[idx] = self.rate * dt * p.mass[idx] / np.sum(p.mass[idx])
        periods = np.zeros(p.dim)
        nl = build_neighbour_list(p.pos, p.h, periods, p.pos.min(axis=0))
        drho = summation_density(p.pos, dm, p.h, nl.offsets, nl.indices, periods, kernel.kind, kernel.sigma)
        rho = p.rho + drho
        m_new = p.mass + dm
        p.u = (p.mass * p.u + dm * self.accreted_energy(rho)) / m_new
        if p.ye is not None and self.accreted_ye is not None:
            p.ye = (p.mass * p.ye + dm * self.accreted_ye) / m_new
            p.abar = m_new / (p.mass / p.abar + dm / self.accreted_abar)
        p.mass, p.rho = m_new, rho
        p.h = smoothing_length(m_new, rho, self.eta, p.dim)
        accreted_by_id[p.ids] += dm
        return float(np.sum(dm))
