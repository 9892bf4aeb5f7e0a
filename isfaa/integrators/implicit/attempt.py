"""One attempt at an implicit step of length dt: Newton over a frozen pair list.

The list (and the Newton matrix's pattern over it) is frozen around the explicit
prediction of the end state, r_0 + dt v_0 + dt^2/2 a_0 and h at rho_0 + dt drho_0 (clipped
to [1/2, 2] rho_0).  Newton starts from y_0, or (``NewtonOptions.predictor``) from the
explicit Euler prediction y_0 + dt f(y_0): closer for dynamical flows (Sedov at K = 20:
4x faster, fewer cuts), farther for a star in equilibrium, where f(y_0) is mostly noise.

A solution that outran the frozen list is solved again on a list rebuilt around it (twice
the skin each time, at most three lists), starting from whichever of the old solution and
the first start has the smaller residual there; the iterations of every pass are counted.
Every residual starts the EOS's T inversion at the step's initial temperatures.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...physics.density import smoothing_length
from ...physics.eos.base import EOSRangeError
from ..state import NumericalInstability, SimState
from .newton import NewtonResult, newton_solve, scaled_norm
from .residual import StepResidual, pack_rates, residual_scales
from .schemes import StepForm

if TYPE_CHECKING:
    from .theta import ImplicitTheta

LIST_PASSES = 3  # lists per attempt: the first, then rebuilt around an outrunning solution
JUMP_FACTOR = 2.0  # a step whose burn heated a particle by more than this x max_dlnT in ln T is retried shorter


@dataclass(kw_only=True)
class Attempt:
    """Newton's ``result`` for the step ``form``, the lists rebuilt around an outrunning
    solution (``rebuilds``) and, where it converged, the solution's ``motion`` about the
    attempt's first list (max |dr|/h + max h growth) and that list's ``skin``."""

    result: NewtonResult
    form: StepForm
    rebuilds: int = 0
    motion: float = float("nan")
    skin: float = float("nan")
    burn: object | None = None  # the solution's ``BurnStep`` where the particles burn


def attempt_step(integ: ImplicitTheta, state: SimState, dt: float) -> Attempt:
    """One Newton solve of the step of length dt from ``state`` (module docstring); on
    success ``state`` holds the end state, its rates and EOS state."""
    p0, f0 = state.particles, state.rates
    dim = p0.dim
    form = integ.step_form(state, dt)
    pos_guess = p0.pos + dt * p0.vel + 0.5 * dt * dt * f0.acc  # explicit prediction of the end state
    integ.domain.wrap(pos_guess)
    h_guess = p0.h
    if integ.physics.evolves_density:
        rho_guess = np.clip(p0.rho + dt * f0.drho, 0.5 * p0.rho, 2.0 * p0.rho)
        h_guess = smoothing_length(p0.mass, rho_guess, integ.eta, dim)
    start = None  # Newton's start: the prediction, then the last solution after a list rebuild
    spent = [0, 0]  # Newton and GMRES iterations of the passes before a list rebuild
    first_list = None
    periods = integ.domain.box_lengths()
    for rebuild in range(LIST_PASSES):
        nl, jac = integ.frozen_list(pos_guess, h_guess, widen=2.0**rebuild)
        if first_list is None:
            first_list = nl  # the adaptive skin measures the motion about its centre
        residual = StepResidual(integ, state, dt, nl, form)
        y0 = residual.y0

        def jacobian(y):
            residual(y)  # the context at y: remembered where y was evaluated lately (the line search's pick)
            residual.assemble(jac)
            return jac.newton_system(form.a), jac

        scale = residual_scales(p0, state.eos_state, f0, dt, y0)
        # the start rates in the unknowns, packed again only for the predictor (the form holds them mixed in)
        first = (euler_start(y0, residual.energy.rates(pack_rates(f0), p0.rho), dt, dim)
                 if integ.newton.predictor else y0)
        # a rebuild pass keeps the old solution unless the step outran its list by far
        start = first if start is None else _best_start(residual, scale, [start, first])
        result = _solve(integ, residual, jacobian, start, scale, form.a)
        result.iterations += spent[0]
        result.linear_iterations += spent[1]
        if not result.converged:
            return Attempt(result=result, form=form, rebuilds=rebuild)
        y = result.y.reshape(y0.shape)
        residual(y, final=True)  # state, rates (with a switch's div v) and context at the solution
        q = residual.q
        if residual.burn is not None:
            jump = burn_jump(integ.physics.burning, residual.burn, residual.ctx.eos_state)
            if jump:
                result.converged, result.reason = False, jump
                return Attempt(result=result, form=form, rebuilds=rebuild)
        if nl.still_valid(q.pos, q.h, periods):  # every pair within 2 max(h_i, h_j) is listed
            state.particles, state.rates = q, residual.rates
            state.eos_state = residual.ctx.eos_state
            motion = first_list.skin - first_list.remaining_skin(q.pos, q.h, periods)
            integ.neighbours.adapt_skin(motion)
            return Attempt(result=result, form=form, rebuilds=rebuild, motion=motion, skin=first_list.skin,
                           burn=residual.burn)
        # outran the frozen list: rebuild it around the solution, with twice the skin, and
        # restart Newton there (pairs gained at the kernel's edge, where W and grad W vanish,
        # change the residual little: mostly zero or one iteration instead of a fresh solve;
        # a step that moved particles far beyond the skin gets a wider list each time)
        pos_guess, h_guess, start = q.pos, q.h, y
        spent = [result.iterations, result.linear_iterations]
        integ.neighbours.drop()
    raise NumericalInstability(f"particles moved beyond the neighbour list {LIST_PASSES} times in one step")


def burn_jump(burning, burn, eos_end) -> str:
    """Why a converged step is refused: its burn heated some particle by more than
    ``JUMP_FACTOR`` x max_dlnT in ln T, |S| (dT/du)_rho / T with the burn's heat S (erg/g
    over the step) at the step's end, or '' where it did not.  The step bound predicts that
    change from the start's heating, which the first steps of fresh fuel underestimate as
    the proton and alpha captures start.  Only the burn's own heat counts: the flow's
    compressions also change T (by 1.06 % in a 6 dt_Courant step of the n = 2000 ignition
    star, where the step bound put the burn's share at ~5e-5), and judged by that the steps
    were held at ~3 dt_Courant while the burning allowed ~600 (docs/measurements.md, "The implicit ignition steps").  A
    refused step is retried at dt/2."""
    heat = np.abs(burn.source) * eos_end.dt_du / eos_end.temperature
    jump = float(np.max(heat)) if heat.size else 0.0
    if jump > JUMP_FACTOR * burning.max_dlnT:
        return f"the burn heated ln T by {jump:.3g} > {JUMP_FACTOR:g} x max_dlnT"
    return ""


def _solve(integ: ImplicitTheta, residual: StepResidual, jacobian, start: np.ndarray, scale: np.ndarray,
           a: float) -> NewtonResult:
    """Newton from ``start``, on a factorisation kept from an earlier step where that one
    may serve (``FactorReuse``), recording a new one where the solve made it."""
    solver, reuse, order = integ.solver, integ.factor_reuse, integ.neighbours.order_version
    factorizations = solver.factorizations
    result = newton_solve(residual, lambda y: jacobian(y.reshape(residual.y0.shape)), start.ravel(), scale.ravel(),
                          solver, integ.newton, factored=reuse.usable(a, order))
    if solver.factorizations != factorizations:
        reuse.made(a, order)
    return result


def _residual_norm(residual: StepResidual, y: np.ndarray, scale: np.ndarray) -> float:
    """Scaled max-norm of the residual at y (inf where y is no valid state)."""
    try:
        return scaled_norm(residual(y), scale.ravel())
    except (NumericalInstability, EOSRangeError):
        return np.inf


def _best_start(residual: StepResidual, scale: np.ndarray, candidates: list) -> np.ndarray:
    """The candidate unknowns with the smallest scaled residual, the earlier on a tie.  Each
    is evaluated once (``StepResidual`` remembers its last two evaluations, so with two
    candidates the winner costs nothing more)."""
    norms = [_residual_norm(residual, y, scale) for y in candidates]
    return candidates[int(np.argmin(norms))]


def euler_start(y0: np.ndarray, f0: np.ndarray, dt: float, dim: int) -> np.ndarray:
    """Explicit Euler start for Newton, y0 + dt f(y0), with the energy unknown and rho kept
    within a factor 2 of their start (an Euler step of a strongly implicit problem can
    overshoot to <= 0; a thermal energy unknown may start <= 0 where T sits at the table's floor)."""
    y = y0 + dt * f0
    for k in (dim, dim + 1):
        half, double = 0.5 * y0[:, k], 2.0 * y0[:, k]
        y[:, k] = np.clip(y[:, k], np.minimum(half, double), np.maximum(half, double))
    return y
