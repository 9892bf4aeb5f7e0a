"""Implicit steps of the SPH equations (seed sections 3-4): theta-method or BDF2.

For the unknowns y = (v, u, rho) of every particle (u, or its thermal part u - u_c(rho)
with ``energy="thermal"``: ``energy.py``) and positions eliminated by r_1 = r_0 + c_x + a v_1:
    F(y_1) = y_1 - y_0 - c_y - a f(x_1, y_1) = 0,
with the scheme's weight a and known parts c (``schemes.py``): the theta-method
(a = theta dt, c = (1 - theta) dt (f(y_0), v_0); theta = 1/2 the centred, trapezoidal,
second-order, A-stable scheme of the seed, theta = 1 backward Euler) or variable-step BDF2
(a = 2/3 dt at a constant step, c from the last step's increments; second order and
L-stable, started by one trapezoidal step).  Newton matrix J = I - a df/dy, assembled
from the enabled terms' analytic blocks over a neighbour list frozen for the step.

The pieces, one job each:
- the scheme and its unknowns: this module (:class:`ImplicitTheta`);
- the residual F and its scales: ``residual.py``;
- Newton's driving over the frozen list, its start and the list's rebuilds: ``attempt.py``;
- the Newton matrix's pattern and the factorisation kept across steps: ``jacobian_reuse.py``;
- the step size (dt = K dt_Courant, cuts, ceiling, landing on outputs): ``step_control.py``;
- the pair list's lifecycle and the Morton order, shared with the explicit integrator:
  ``NeighbourManager`` (``isfaa/neighbours/manager.py``), here with sorted rows, a list
  kept while half its skin is left around the predicted end state, and with
  ``skin_safety`` > 0 the next list's skin that multiple of the last step's motion about
  its list's centre, within [0.1, 1] x ``skin``.
Every step records iterations, final residual and whether dt was cut.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...neighbours.cell_list import NeighbourList
from ...neighbours.manager import NeighbourManager
from ...particles.particle_set import Domain, ParticleSet
from ...physics.assembly import Physics
from ...physics.jacobian import BlockJacobian
from ...timing import Timers
from ..burning import burning_timestep, commit_burn
from ..state import SimState, StepRecord, permute_rates, previous_temperature
from ..timestep import TimestepControl, state_courant_dt
from .attempt import Attempt, attempt_step
from .energy import energy_variable
from .jacobian_reuse import FactorReuse, MatrixPattern
from .newton import NewtonOptions, NewtonResult
from .preconditioners import make_linear_solver
from .residual import pack_rates, pack_state
from .schemes import SCHEMES, StepForm, StepHistory, bdf2_form, theta_form
from .step_control import StepSizeControl

LIST_RESERVE = 0.5  # a frozen list is kept while this fraction of its skin is left around the predicted end state


@dataclass(kw_only=True)
class ImplicitTheta:
    """The implicit integrator (module docstring).  ``skin``, ``skin_safety`` and
    ``sort_every`` configure its :class:`NeighbourManager` (``neighbours``);
    ``courant_multiple``, ``dt_growth``, ``cut_hold`` and ``regrowth_work_ratio`` its
    :class:`StepSizeControl` (``step_size``), both made at construction."""

    physics: Physics
    domain: Domain
    control: TimestepControl
    eta: float = 1.2
    courant_multiple: float = 1.0
    theta: float = 0.5
    newton: NewtonOptions = field(default_factory=NewtonOptions)
    skin: float = 0.1
    skin_safety: float = 0.0
    sort_every: int = 20
    dt_growth: float = 2.0
    cut_hold: int = 2
    regrowth_work_ratio: float = 0.0
    scheme: str = "theta"   # "theta" | "bdf2" (schemes.py)
    energy: str = "total"   # the energy unknown: "total" u or "thermal" u - u_c(rho) (energy.py)
    timers: Timers = field(default_factory=Timers)
    name: str = "implicit_theta"

    def __post_init__(self) -> None:
        if not 0.5 <= self.theta <= 1.0:
            raise ValueError(f"theta must be in [0.5, 1], got {self.theta}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"implicit scheme must be one of {', '.join(SCHEMES)}, got '{self.scheme}'")
        if self.physics.burning is not None and self.scheme != "theta":
            raise ValueError("nuclear burning takes each step's source whole, which a BDF2 history would "
                             "count twice: use implicit_scheme=theta")
        self.energy_variable(None)  # an unknown name, or an EOS without a cold part, fails here
        nvar = self.physics.kernel.dim + 2
        self.solver = make_linear_solver(self.timers, self.newton.preconditioner, nvar)
        self.neighbours = NeighbourManager(domain=self.domain, skin=self.skin, sort_every=self.sort_every,
                                           sort_rows=True, skin_safety=self.skin_safety)
        self.pattern = MatrixPattern(nvar)
        self.factor_reuse = FactorReuse(self.newton)
        self.step_size = StepSizeControl(courant_multiple=self.courant_multiple, growth=self.dt_growth,
                                         hold=self.cut_hold, work_ratio=self.regrowth_work_ratio)
        self._history: StepHistory | None = None  # the last step's increments (BDF2)
        self._rebuilds_in_step = 0
        self._converged: Attempt | None = None  # the last converged attempt

    @property
    def neighbour_builds(self) -> int:
        return self.neighbours.builds

    @property
    def matrix_stats(self) -> dict[str, float]:
        """Rows, non-zeros and fill of the Newton matrix over the current list."""
        return self.pattern.stats

    # -- rates at a state -------------------------------------------------------
    def evaluate(self, p: ParticleSet, nl: NeighbourList, t_guess=None, record_switch: bool = True,
                 gravity_plan=None):
        """(rates, context) of the particles ``p`` over the pair list ``nl``."""
        return self.physics.evaluate(p, nl, self.timers, t_guess, record_switch, gravity_plan)

    def start(self, state: SimState) -> None:
        self.neighbours.maybe_sort(state.particles, force=True)
        self._history = None  # a (resumed) run's first step has no previous one
        nl, _ = self.frozen_list(state.particles.pos, state.particles.h)
        state.rates, ctx = self.evaluate(state.particles, nl)
        state.eos_state = ctx.eos_state

    def refresh(self, state: SimState) -> None:
        """Re-evaluate the rates after the particles were changed between steps.  A BDF2
        history is dropped: the change (e.g. an accretion load) is a jump, and as an ODE code
        restarts its multistep formula at a discontinuity the next step is trapezoidal
        (kept across loads, the accreting 1000-particle star's T_c went x 0.743 over 15 s at
        K = 100 where explicit gives x 1.308 and a restart, here theta = 1/2 throughout, x 1.217)."""
        self._history = None
        nl, _ = self.frozen_list(state.particles.pos, state.particles.h)
        state.rates, ctx = self.evaluate(state.particles, nl, previous_temperature(state))
        state.eos_state = ctx.eos_state

    def courant_dt(self, state: SimState) -> tuple[float, float, float]:
        return state_courant_dt(state, self.control, self.physics.propagates_sound)

    def restore_step_control(self, series: dict) -> None:
        """The step ceiling a resumed run had at its snapshot (``StepSizeControl.restore``)."""
        self.step_size.restore(series)

    # -- neighbour list and Jacobian pattern frozen over a step -----------------------
    def frozen_list(self, pos: np.ndarray, h: np.ndarray, widen: float = 1.0) -> tuple[NeighbourList, BlockJacobian]:
        """A pair list valid around the positions and smoothing lengths ``pos``, ``h`` (the
        step's predicted end state) with LIST_RESERVE of ``widen`` x the next list's skin
        to spare, reusing the current one, and with it the Jacobian pattern and PARDISO's
        symbolic analysis; and the Newton matrix's pattern over it."""
        with self.timers.section("neighbours"):
            nl = self.neighbours.around(pos, h, skin=self.neighbours.next_skin * widen, reserve=LIST_RESERVE)
        return nl, self.pattern.over(nl)

    # -- one step ---------------------------------------------------------------
    def step(self, state: SimState, dt_limit: float) -> StepRecord:
        self.factor_reuse.begin_step()
        self._maybe_sort(state)
        dt_courant, dt_cfl, dt_force, dt_diff = self.courant_dt(state)
        dt_burn = burning_timestep(self.physics, state)
        dt, target = self.step_size.first_try(dt_courant, dt_limit, cap=dt_burn)
        p_start = state.particles
        self._rebuilds_in_step = 0
        solved = self.step_size.solve(lambda dt: self._attempt(state, dt), dt, target, dt_courant)
        dt, p, last = solved.dt, state.particles, self._converged
        if self.scheme == "bdf2":
            self._history = StepHistory.between(p_start, p, self.unknowns(p_start), self.unknowns(p), dt,
                                                self.domain)
        state.time += dt
        state.step += 1
        e_pot = 0.5 * float(np.sum(p.mass * state.rates.potential))
        extra = {"newton_iterations": solved.iterations, "newton_residual": solved.result.norms[-1],
                 "rejected_steps": solved.rejected,
                 "dt_cut": float(solved.rejected > 0 or dt < target * (1 - 1e-12)),
                 "linear_iterations": solved.linear_iterations, "list_rebuilds": self._rebuilds_in_step,
                 "list_motion": last.motion, "list_skin": last.skin, "step_order": float(last.form.order)}
        if last.burn is not None:
            extra.update(commit_burn(self.physics.burning, p_start.xmass, p, last.burn, dt_burn))
        return StepRecord(t=state.time, dt=dt, dt_courant=dt_courant, dt_cfl=dt_cfl, dt_force=dt_force,
                          dt_density=np.inf, e_kin=p.kinetic_energy(), e_int=p.internal_energy(), e_pot=e_pot,
                          momentum=p.momentum(), extra=extra, dt_diffusion=dt_diff)

    def _attempt(self, state: SimState, dt: float) -> NewtonResult:
        """One Newton solve of the step of length dt (``attempt.py``); on success ``state``
        holds the end state."""
        attempt = attempt_step(self, state, dt)
        self._rebuilds_in_step += attempt.rebuilds
        if attempt.result.converged:
            self._converged = attempt
        return attempt.result

    def _maybe_sort(self, state: SimState) -> None:
        order = self.neighbours.maybe_sort(state.particles)
        if order is not None:
            permute_rates(state, order)
            if self._history is not None:
                self._history = self._history.permuted(order)

    # -- the scheme -------------------------------------------------------------
    def energy_variable(self, p: ParticleSet | None):
        """The energy unknown of steps from the particles ``p`` (their Y_e; ``energy.py``)."""
        return energy_variable(self.energy, self.physics.eos, None if p is None else p.ye,
                               None if p is None else p.abar)

    def unknowns(self, p: ParticleSet) -> np.ndarray:
        """The step's unknowns (v, u or e, rho) at the particles ``p``, (n, d + 2)."""
        return self.energy_variable(p).pack(pack_state(p))

    def step_form(self, state: SimState, dt: float) -> StepForm:
        """The scheme's weight and known parts of a step of length dt from ``state``."""
        p0 = state.particles
        f0 = self.energy_variable(p0).rates(pack_rates(state.rates), p0.rho)
        if self.scheme == "bdf2":
            return bdf2_form(dt, p0, f0, self._history)
        return theta_form(self.theta, dt, p0.vel, f0)
