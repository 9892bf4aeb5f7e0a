"""What both integrators do with a burning scene (``physics/burning``): the step bound,
the explicit integrator's self-heating burn, and each step's composition and energy
bookkeeping."""
from __future__ import annotations

import numpy as np

from ..particles.particle_set import ParticleSet
from .state import NumericalInstability, SimState

SELF_HEATING_ITERATIONS = 30
SELF_HEATING_TOLERANCE = 1e-10  # max |du| / u of the explicit burn's Newton on u


def burning_timestep(physics, state: SimState) -> float:
    """The burning's bound on the next step (inf without burning): |dT/dt| dt <= max_dlnT T
    at the step's start (``NuclearBurning.timestep``)."""
    burning, p = physics.burning, state.particles
    if burning is None or state.eos_state is None:
        return np.inf
    return burning.timestep(p.xmass, p.rho, state.eos_state)


def commit_burn(burning, x_start: np.ndarray, p: ParticleSet, burn, dt_burn: float) -> dict[str, float]:
    """Give the particles ``p`` (the step's end; ``x_start``: their mass fractions at its
    start) the burn's composition and their Y_e and abar from it; return the step's record: energy released ``e_nuc_step`` and lost to
    neutrinos ``e_nu_step`` (erg), and the burning's step bound ``dt_burn``."""
    p.xmass = burn.xmass
    p.ye, p.abar, _ = burning.moments(p.xmass)
    return {"e_nuc_step": burn.released(p.mass, x_start, burning.network), "e_nu_step": burn.lost(p.mass),
            "dt_burn": dt_burn}


def explicit_burn(physics, p: ParticleSet, dt: float, rho0: np.ndarray, temp0: np.ndarray):
    """The explicit step's burn, operator-split and self-heating: at the particles' (rho, u)
    after the hydrodynamic update, find u' = u + S(rho, T(rho, u'), X0) by Newton on u'
    (dS/du' = dS/dT dT/du'), with the burn of ``burn.py`` from the step's start (``rho0``,
    ``temp0``) at each iterate.
    Returns the burn at the solution and its heat S (u' - u to the tolerance); ``p.u`` is
    left at u."""
    burning = physics.burning
    u_hydro = p.u.copy()
    trial = p.copy()
    start = burning.start(p.xmass, rho0, temp0, dt)
    act = start.active  # the particles colder than min_temperature do not burn: no EOS work
    temp = np.array(temp0, dtype=np.float64)

    def burn_at(trial):
        state = physics.eos_state(trial, act, t_guess=temp)
        temp[act] = state.temperature
        try:
            return state, burning.step(start, p.rho, temp)
        except FloatingPointError as err:
            raise NumericalInstability(str(err)) from None

    for _ in range(SELF_HEATING_ITERATIONS):
        state, burn = burn_at(trial)
        g = trial.u[act] - u_hydro[act] - burn.source[act]
        # Newton on u' (damped where the burn's heating outgrows u': 1 - dS/du' <= 0.1 means
        # the step is near a runaway within itself, which the step bound should prevent)
        du = -g / np.maximum(1.0 - burn.ds_dt[act] * state.dt_du, 0.1)
        trial.u[act] = trial.u[act] + du
        if len(act) == 0 or np.max(np.abs(du) / np.abs(trial.u[act])) < SELF_HEATING_TOLERANCE:
            _, burn = burn_at(trial)
            return burn, burn.source  # the heat is the burn's own, so the bookkeeping closes
    raise NumericalInstability(f"self-heating burn did not converge in {SELF_HEATING_ITERATIONS} iterations "
                               f"(dt = {dt:.4g} s)")
