"""Kick-drift-kick leapfrog with predicted velocities (second order, as in GADGET-2 and
Phantom, Price et al. 2018 PASA 35, e031 eqs. 68-71):

  v_{1/2} = v_0 + dt/2 a_0,   r_1 = r_0 + dt v_{1/2}
  rates a_1, du_1, drho_1 at (r_1, v_0 + dt a_0, u_0 + dt du_0, rho_0 + dt drho_0)
  v_1 = v_{1/2} + dt/2 a_1   (u and rho alike)
One rate evaluation per step; the end-of-step rates start the next step.  Nuclear burning
(``integrators/burning.py``) is operator-split: a self-heating burn per particle
(``physics/burning/burn.py``) at the predicted end state, before the end rates are evaluated, with dt bounded
by the burning's temperature change.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..neighbours.manager import NeighbourManager
from ..particles.particle_set import Domain, ParticleSet
from ..physics.assembly import Physics
from ..physics.density import smoothing_length
from ..timing import Timers
from .burning import burning_timestep, commit_burn, explicit_burn
from .state import NumericalInstability, SimState, StepRecord, check_state, permute_rates, previous_temperature
from .timestep import TimestepControl, density_timestep, state_courant_dt


@dataclass(kw_only=True)
class ExplicitKDK:
    physics: Physics
    domain: Domain
    control: TimestepControl
    eta: float = 1.2
    neighbours: NeighbourManager = None
    timers: Timers = field(default_factory=Timers)
    name: str = "explicit_kdk"

    def __post_init__(self) -> None:
        if self.neighbours is None:
            self.neighbours = NeighbourManager(domain=self.domain)

    # -- rates -----------------------------------------------------------------
    def evaluate(self, state: SimState) -> None:
        p = state.particles
        nl = None
        if self.physics.needs_pairs:
            with self.timers.section("neighbours"):
                nl = self.neighbours.current(p)
        state.rates, state.eos_state = self.physics.rates(p, nl, self.timers, previous_temperature(state))

    def refresh(self, state: SimState) -> None:
        """Re-evaluate the rates after the particles were changed between steps."""
        self.evaluate(state)

    def start(self, state: SimState) -> None:
        """Sort particles along the Z curve and evaluate the initial rates."""
        self.neighbours.maybe_sort(state.particles, force=True)
        self.evaluate(state)

    def restore_step_control(self, series: dict) -> None:
        """Nothing to restore on resume: every step's dt follows from the state alone."""

    def courant_dt(self, state: SimState) -> tuple[float, float, float]:
        return state_courant_dt(state, self.control, self.physics.propagates_sound)

    @property
    def neighbour_builds(self) -> int:
        return self.neighbours.builds

    # -- one step --------------------------------------------------------------
    def step(self, state: SimState, dt_limit: float) -> StepRecord:
        """Advance by min(dt_Courant, dt_limit); return the step's record."""
        order = self.neighbours.maybe_sort(state.particles)
        if order is not None:
            permute_rates(state, order)
        dt_courant, dt_cfl, dt_force, dt_diff = self.courant_dt(state)
        dt_rho = density_timestep(state.particles.rho, state.rates.drho, self.control)
        dt_burn = burning_timestep(self.physics, state)
        dt = min(dt_courant, dt_rho, dt_limit, dt_burn)
        if not np.isfinite(dt) or dt <= 0:
            raise NumericalInstability(f"no finite time step (dt_Courant = {dt_courant})")
        p, r0 = state.particles, state.rates
        rho0 = p.rho  # the burn's start state (the update below makes new arrays)
        with self.timers.section("update"):
            v_half = p.vel + 0.5 * dt * r0.acc
            u_half = p.u + 0.5 * dt * r0.du
            rho_half = p.rho + 0.5 * dt * r0.drho
            p.pos += dt * v_half
            self.domain.wrap(p.pos)
            p.vel = p.vel + dt * r0.acc
            p.u = p.u + dt * r0.du
            self._set_density(p, p.rho + dt * r0.drho)
        extra = {}
        if self.physics.burning is not None:
            x_start = p.xmass
            with self.timers.section("burning"):
                burn, heat = explicit_burn(self.physics, p, dt, rho0, state.eos_state.temperature)
            p.u = p.u + heat
            u_half = u_half + heat
            extra = commit_burn(self.physics.burning, x_start, p, burn, dt_burn)
        self.evaluate(state)
        r1 = state.rates
        with self.timers.section("update"):
            p.vel = v_half + 0.5 * dt * r1.acc
            p.u = u_half + 0.5 * dt * r1.du
            self._set_density(p, rho_half + 0.5 * dt * r1.drho)
        check_state(p, state.time + dt)
        state.time += dt
        state.step += 1
        e_pot = 0.5 * float(np.sum(p.mass * r1.potential))
        return StepRecord(t=state.time, dt=dt, dt_courant=dt_courant, dt_cfl=dt_cfl, dt_force=dt_force,
                          dt_density=dt_rho, e_kin=p.kinetic_energy(), e_int=p.internal_energy(), e_pot=e_pot,
                          momentum=p.momentum(), dt_diffusion=dt_diff, extra=extra)

    def _set_density(self, p: ParticleSet, rho: np.ndarray) -> None:
        if self.physics.evolves_density:
            p.rho = rho
            p.h = smoothing_length(p.mass, rho, self.eta, p.dim)
