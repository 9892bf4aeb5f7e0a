"""Relaxation of a particle star to SPH hydrostatic equilibrium by damped dynamics.

The explicit KDK integrator of the run advances the star while every step multiplies
the velocities by exp(-dt / t_damp) (Lucy 1977; Price et al. 2018, PASA 35, e031, sec. 3.2.2):
  phase 1 (isothermal): u is reset to the EOS value u(rho, T) after each step, T the
           temperature each particle is given (``reset_energy``: the 1D model's T0, or a hot
           core's), so the star settles at that entropy profile (as Phantom's relax-o-matic
           holds s(m), Lau et al. 2022, MNRAS 512, 5462, appendix C);
  phase 2 (adiabatic; ``isothermal_rounds``: the rounds reset u as phase 1 does, the
           probes stay adiabatic): damped rounds of ``round_time`` alternate with undamped probes:
           the star, released from rest, is followed for ``probe_time``; it counts as
           relaxed when the probe's kinetic energy stays below ``tol`` |E_grav|, and the
           state at the start of that probe is returned.
A damped star creeps with v ~ a t_damp, so E_kin under damping says little; the
undamped probe measures what the run will see.  Density is advanced by the continuity
equation, as in the runs, so the relaxed state is an equilibrium of the same equations.
Near-critical damping of the fundamental mode (period ~3.6 t_dyn at 1.2 Msun) is
t_damp ~ 0.3 t_dyn.

A viscosity switch of the physics (per-particle alpha) runs here as in the run: with
alpha = 1 throughout, the artificial viscosity itself holds the star in a slow viscous
creep, the probes see little kinetic energy, and the released star then pulsates at
the ~2 % level in rho_c once the switch lowers alpha (measured at N = 2000).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..integrators import ExplicitKDK, SimState, TimestepControl
from ..neighbours.manager import NeighbourManager
from ..particles.particle_set import Domain, ParticleSet
from ..physics.assembly import Physics


class RelaxationError(RuntimeError):
    """The damped relaxation did not reach its tolerance within ``RelaxOptions.max_time``."""


@dataclass(frozen=True)
class RelaxOptions:
    t_dyn: float                  # 1 / sqrt(G rho_mean) of the model (s)
    tol: float = 1e-4             # max E_kin / |E_grav| of an undamped probe from rest
    damping: float = 0.3          # t_damp in units of t_dyn
    isothermal_time: float = 2.0  # duration of phase 1 (t_dyn)
    round_time: float = 1.0       # damped time between probes (t_dyn)
    probe_time: float = 1.0       # undamped probe duration (t_dyn)
    max_time: float = 30.0        # give up after this much simulated time (t_dyn)
    courant: float = 0.3
    force_factor: float = 0.25
    # phase 2's damped rounds also reset u (not only phase 1): each probe then starts from
    # u(rho, T) exactly, and the state returned is that of the profile asked, in equilibrium
    isothermal_rounds: bool = False


@dataclass
class RelaxResult:
    particles: ParticleSet
    time: float          # simulated relaxation time (s), probes included
    steps: int
    e_kin_ratio: float   # max E_kin/|E_grav| of the last probe
    probes: int
    converged: bool


def relax_star(physics: Physics, domain: Domain, particles: ParticleSet, eta: float,
               reset_energy: Callable[[ParticleSet], np.ndarray], opt: RelaxOptions,
               log: Callable[[str], None] | None = None) -> RelaxResult:
    """Damp ``particles`` to equilibrium; ``reset_energy(p)`` is phase 1's u(rho, T) of each
    particle of ``p`` (rows in any order: a particle is known by ``p.ids``)."""
    integ = ExplicitKDK(physics=physics, domain=domain,
                        control=TimestepControl(courant=opt.courant, force_factor=opt.force_factor), eta=eta,
                        neighbours=NeighbourManager(domain=domain))
    state = SimState(particles)
    state.particles.u = reset_energy(state.particles)
    integ.start(state)
    switch = physics.viscosity_switch
    if switch is not None:
        switch.initialise(state.particles, state.rates)
    t_damp = opt.damping * opt.t_dyn

    def advance(duration: float, damped: bool, isothermal: bool = False) -> float:
        """Advance ``duration``; return the max E_kin/|E_grav| seen."""
        t_stop, worst = state.time + duration, 0.0
        while state.time < t_stop:
            rec = integ.step(state, t_stop - state.time)
            worst = max(worst, rec.e_kin / abs(rec.e_pot))
            if switch is not None:
                switch.advance(state.particles, state.rates, state.eos_state, rec.dt)
            if damped:
                state.particles.vel *= np.exp(-rec.dt / t_damp)
            if isothermal:
                state.particles.u = reset_energy(state.particles)
        return worst

    advance(opt.isothermal_time * opt.t_dyn, damped=True, isothermal=True)
    probes, ratio = 0, np.inf
    while state.time < opt.max_time * opt.t_dyn:
        advance(opt.round_time * opt.t_dyn, damped=True, isothermal=opt.isothermal_rounds)
        state.particles.vel[:] = 0.0
        integ.evaluate(state)
        start = (copy.deepcopy(state.particles), state.time, state.step)
        ratio = advance(opt.probe_time * opt.t_dyn, damped=False)
        probes += 1
        if log is not None:
            log(f"relax: probe {probes} at {start[1] / opt.t_dyn:.1f} t_dyn: max E_kin/|E_grav| = {ratio:.2e}")
        if ratio < opt.tol:
            return RelaxResult(_without_switch_state(start[0]), state.time, state.step, float(ratio), probes, True)
    return RelaxResult(_without_switch_state(state.particles), state.time, state.step, float(ratio), probes, False)


def _without_switch_state(p: ParticleSet) -> ParticleSet:
    """The relaxed star as a model: the run starts its own alpha history at alpha_min."""
    p.alpha = p.div_v = None
    return p
