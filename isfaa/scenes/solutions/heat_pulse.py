"""A Gaussian temperature pulse diffusing in a uniform medium at rest (constant diffusivity D):

    dT/dt = D lap T,   T(r, 0) = T_0 + dT_0 exp(-r^2 / (2 s_0^2))
    T(r, t) = T_0 + dT_0 (s_0^2 / s^2)^(d/2) exp(-r^2 / (2 s^2)),   s^2 = s_0^2 + 2 D t

(the heat kernel convolved with the initial Gaussian; Carslaw & Jaeger 1959, section 10.2),
summed over the periodic images of the pulse in a box of side L (the 3^d nearest: the next
ring lies 3L/2 away, where the pulse is ~exp(-9 L^2 / (8 s^2)), below 1e-24 for s <= L/5).
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np


@dataclass(frozen=True)
class HeatPulse:
    dim: int
    diffusivity: float     # D = kappa / (rho c_v)
    width: float           # s_0
    amplitude: float       # dT_0
    background: float      # T_0
    box: float             # L (periodic), or inf

    def width_at(self, t: float) -> float:
        return float(np.sqrt(self.width**2 + 2.0 * self.diffusivity * t))

    def peak_excess(self, t: float) -> float:
        """T - T_0 at the centre of the pulse, without its images."""
        return self.amplitude * (self.width / self.width_at(t)) ** self.dim

    def temperature(self, pos: np.ndarray, t: float) -> np.ndarray:
        s2 = self.width_at(t) ** 2
        shifts = [0.0] if not np.isfinite(self.box) else [-self.box, 0.0, self.box]
        excess = np.zeros(len(pos))
        for shift in product(shifts, repeat=self.dim):
            r2 = np.sum((pos + np.asarray(shift)) ** 2, axis=1)
            excess += np.exp(-0.5 * r2 / s2)
        return self.background + self.peak_excess(t) * excess
