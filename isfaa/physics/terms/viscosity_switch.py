"""Per-particle artificial-viscosity alpha: the Cullen & Dehnen (2010, MNRAS 408, 669)
switch, in the form used by Phantom (Price et al. 2018, PASA 35, e031, eqs. 40-42).

Shock indicator from the time derivative of the velocity divergence, limited in shear:

    A_i      = xi_i max(-d(div v_i)/dt, 0),   xi_i = |div v|^2 / (|div v|^2 + |curl v|^2 + 1e-4 (c/h)^2)
    alpha_loc = min(10 h_i^2 A_i / c_i^2, alpha_max)
    alpha_i  <- alpha_loc                                         if alpha_loc >= alpha_i
    alpha_i  <- alpha_loc + (alpha_i - alpha_loc) exp(-dt / tau_i) otherwise,
    tau_i    = h_i / (sigma_decay c_i),   sigma_decay = 0.1,

with alpha_i >= alpha_min.  Shocks get alpha_max before the pre-shock flow converges;
a star in equilibrium, whose particle noise would otherwise be heated by alpha = 1 at
every approach (T_c of a cold white dwarf doubles in ~10 dynamical times), keeps
alpha ~ v_noise / c.

The update is operator-split: after every step, from the divergence at the start and
end of the step (d(div v)/dt = (div_1 - div_0)/dt, the Phantom form evaluates it from
the acceleration gradient instead); alpha is constant within a step, so the implicit
Newton solve and its Jacobian see fixed coefficients, and the rates of the step just
taken keep the alpha they were computed with.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CullenDehnenSwitch:
    alpha_max: float = 1.0
    alpha_min: float = 0.0
    sigma_decay: float = 0.1

    def __post_init__(self) -> None:
        if not 0.0 <= self.alpha_min <= self.alpha_max:
            raise ValueError(f"parameter 'alpha_min' must be in [0, alpha] under the alpha switch, "
                             f"got alpha_min={self.alpha_min}, alpha={self.alpha_max}")

    def initialise(self, p, rates) -> None:
        """Start every particle at alpha_min, with the current divergence as the reference."""
        p.alpha = np.full(p.n, self.alpha_min)
        p.div_v = np.array(rates.div_v, dtype=float)

    def advance(self, p, rates, eos_state, dt: float) -> None:
        """alpha and the stored divergence after a step of length dt (new arrays)."""
        if rates.div_v is None or dt <= 0:
            return
        cs = eos_state.sound_speed
        div, curl = rates.div_v, rates.curl_v
        guard = 1e-4 * (cs / p.h) ** 2
        xi = div**2 / (div**2 + curl**2 + guard)
        source = xi * np.maximum(-(div - p.div_v) / dt, 0.0)
        alpha_loc = np.minimum(10.0 * p.h**2 * source / cs**2, self.alpha_max)
        tau = p.h / (self.sigma_decay * cs)
        decayed = alpha_loc + (p.alpha - alpha_loc) * np.exp(-dt / tau)
        p.alpha = np.maximum(np.where(alpha_loc >= p.alpha, alpha_loc, decayed), self.alpha_min)
        p.div_v = np.array(div, dtype=float)


SWITCHES = ("none", "cullen-dehnen")


def make_alpha_switch(name: str, alpha: float, alpha_min: float):
    if name == "none":
        return None
    if name == "cullen-dehnen":
        return CullenDehnenSwitch(alpha, alpha_min)
    raise ValueError(f"parameter 'alpha_switch' must be one of {', '.join(SWITCHES)}, got '{name}'")
