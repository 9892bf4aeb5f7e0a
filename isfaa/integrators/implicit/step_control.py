"""The implicit step's size: dt = K dt_Courant, halved while Newton fails, under a
ceiling after a rejected step with exponential back-off (:class:`StepSizeControl`).

The implicit step's target is dt = K dt_Courant; a step whose Newton solve fails is cut
(dt/2 until it converges; given up below ``MIN_DT_FRACTION`` dt_Courant).  Growing straight back to the target makes a run whose target
lies beyond what Newton can solve pay one failed solve (up to ``newton_max_iter``
iterations) on every step: measured on a 1000-particle white dwarf at K = 100, 85 % of the
GMRES iterations went into such repeats.  So after a cut dt is held at the converged value
for ``hold`` steps, then may grow by ``growth`` per step; if that regrowth is rejected, the
next hold is twice as long (up to ``max_hold``), the back-off of congestion control; a
regrowth that reaches the target clears the ceiling and resets the hold.  ``hold = 0``
gives the plain regrowth by ``growth`` per step.

A regrowth can also converge and still not pay: on the 2000-particle white dwarf at
K = 1000 a held 0.75 s step costs ~40 GMRES iterations, its regrowth to 1.5 s 460 (14
Newton iterations), 6x the work per simulated second.  With ``work_ratio`` > 0 a regrowth
whose work per unit time, (Newton + GMRES iterations) / dt, exceeds ``work_ratio`` times
that of the last held step counts as failed although it is kept: dt returns to the held
value and the next hold doubles, as after a rejected regrowth (a work-per-time step
control, the criterion of choosing dt by cost per unit time rather than by convergence).

The ceiling is a function of the accepted steps' (dt, cut or not, target, work) alone, so
a resumed run rebuilds it from its run file (:meth:`CutCeiling.replay`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..state import ConvergenceFailure, NumericalInstability
from .newton import NewtonResult

LANDING_STRETCH = 0.02  # a step may grow by this fraction to land on the next output time
MIN_DT_FRACTION = 1e-3  # give up when dt falls below this fraction of dt_Courant


def landing_step(dt: float, dt_limit: float, stretch: float = LANDING_STRETCH) -> float:
    """The step towards an output time ``dt_limit`` ahead: ``dt``, or ``dt_limit / n`` when
    n = floor(dt_limit / dt) steps of at most (1 + stretch) dt land on it exactly.  Without
    this a run whose dt does not divide the output interval ends each interval with a
    sliver step that costs an implicit step's fixed costs (Jacobian, preconditioner set-up)
    for almost no time: 10 of 50 steps of the 1e4 white dwarf at K = 90 (0.374 s steps,
    1.5 s outputs) were 1-6 ms long and took 31 s of its 823 s.  An unbounded
    ``dt_limit`` (no output ahead, as in the benchmarks' fixed-count steps) keeps dt."""
    if not math.isfinite(dt_limit):
        return dt
    if dt >= dt_limit:
        return dt_limit
    n = math.floor(dt_limit / dt)
    return dt_limit / n if dt_limit <= n * (1.0 + stretch) * dt else dt


def judged_work(newton: float, linear: float) -> float | None:
    """A step's work for the ceiling, Newton + GMRES iterations, or None (not judged) where
    Newton took at most one iteration: that is the floor of a step's count (``newton_min_iter``
    = 1), reached where Newton has slack, and its work per unit time only grows as dt shrinks.
    Judged by it, the 1e4 ignition star at K = 100 stayed at 1.65 dt_Courant for 160 steps:
    held steps of 1 + 1 iterations, each regrowth to 3.3 dt_Courant (2 + 3) refused, while the
    steps of 12.9 dt_Courant before the cuts had cost 1.8-3.8x less wall time per simulated
    second (docs/measurements.md, "The implicit ignition steps")."""
    if not math.isfinite(newton) or newton <= 1:
        return None
    return float(newton + linear)


@dataclass(kw_only=True)
class CutCeiling:
    growth: float = 2.0
    hold: int = 2
    max_hold: int = 64
    cap: float | None = None  # largest dt allowed now (None: no ceiling)
    steps_left: int = 0  # steps still held at ``cap``
    next_hold: int = -1  # hold after the next cut (-1: ``hold``)
    work_ratio: float = 0.0  # a regrowth costing more than this x the held work per unit time fails (0: off)
    held_rate: float | None = None  # work per unit time of the last step held at ``cap``

    def limit(self) -> float:
        """The largest dt the next step may try."""
        if self.cap is None:
            return float("inf")
        return self.cap if self.steps_left > 0 else self.cap * self.growth

    def record(self, dt: float, rejected: bool, target: float, work: float | None = None) -> None:
        """Update after a step accepted with ``dt`` after ``rejected`` cuts (target: K dt_Courant;
        ``work``: its Newton + GMRES iterations, failed attempts included; None: not judged)."""
        regrowing = self.cap is not None and self.steps_left == 0 and dt > self.cap
        if rejected:
            self._hold_after_cut(dt, failed_regrowth=self.cap is not None and self.steps_left == 0)
            return
        if self.cap is None:
            return
        if regrowing and self._uneconomic(dt, work):
            self._hold_after_cut(self.cap, failed_regrowth=True)  # kept, but dt returns to the held value
            return
        if self.steps_left > 0:
            self.steps_left -= 1
        elif regrowing:
            self.cap = dt
        if not regrowing and dt >= self.cap * (1.0 - 1e-12):
            self.held_rate = None if work is None else work / dt
        if dt >= target * (1.0 - 1e-12):
            self.cap, self.steps_left, self.next_hold, self.held_rate = None, 0, -1, None

    def _hold_after_cut(self, dt: float, failed_regrowth: bool) -> None:
        length = self.hold if self.next_hold < 0 else self.next_hold
        if failed_regrowth and self.hold > 0:
            length = min(max(2 * length, 1), self.max_hold)
        if dt != self.cap:
            self.held_rate = None  # a new held dt: its work rate is not known yet
        self.cap, self.steps_left, self.next_hold = dt, length, length

    def _uneconomic(self, dt: float, work: float | None) -> bool:
        """Whether a converged regrowth to ``dt`` cost more per unit time than ``work_ratio``
        times the last held step."""
        if self.work_ratio <= 0 or work is None or self.held_rate is None:
            return False
        return work / dt > self.work_ratio * self.held_rate

    def replay(self, dts, rejected, targets, work=None) -> None:
        """Apply ``record`` to a run's accepted steps in order (rows with a NaN dt, such as
        a run file's initial row, are skipped): the state the live run had after them.
        ``work``: each step's Newton + GMRES iterations (None: not recorded)."""
        work = [None] * len(dts) if work is None else work
        for dt, cuts, target, w in zip(dts, rejected, targets, work):
            if math.isfinite(dt):
                self.record(float(dt), bool(cuts > 0), float(target),
                            None if w is None or not math.isfinite(w) else float(w))


@dataclass(kw_only=True)
class SolvedStep:
    """A step's converged Newton ``result`` at length ``dt`` after ``rejected`` halvings;
    ``iterations`` and ``linear_iterations`` count every attempt's."""

    result: NewtonResult
    dt: float
    rejected: int
    iterations: int
    linear_iterations: int


@dataclass(kw_only=True)
class StepSizeControl:
    """dt = ``courant_multiple`` x dt_Courant under the :class:`CutCeiling` (``growth``,
    ``hold``, ``work_ratio``), landing on the next output time (:func:`landing_step`);
    an attempt that fails is retried at dt/2."""

    courant_multiple: float = 1.0
    growth: float = 2.0
    hold: int = 2
    work_ratio: float = 0.0
    ceiling: CutCeiling = field(init=False)

    def __post_init__(self) -> None:
        self.ceiling = self._new_ceiling()

    def _new_ceiling(self) -> CutCeiling:
        return CutCeiling(growth=self.growth, hold=self.hold, work_ratio=self.work_ratio)

    def first_try(self, dt_courant: float, dt_limit: float, cap: float = np.inf) -> tuple[float, float]:
        """(dt of the step's first attempt, the target min(K dt_Courant, ``cap``)), ``dt_limit``
        ahead of the next output time; ``cap``: a physics bound on the step (e.g. burning's
        temperature change), which is no cut."""
        target = min(self.courant_multiple * dt_courant, cap)
        dt = min(target, self.ceiling.limit())
        if not np.isfinite(dt) or dt <= 0 or dt_limit <= 0:
            raise NumericalInstability(f"no finite time step (dt_Courant = {dt_courant}, limit {dt_limit})")
        return landing_step(dt, dt_limit), target  # no sliver step before the next output time

    def solve(self, attempt: Callable[[float], NewtonResult], dt: float, target: float,
              dt_courant: float) -> SolvedStep:
        """``attempt(dt)`` until it converges, halving dt after each failure (ConvergenceFailure
        below MIN_DT_FRACTION dt_Courant); the ceiling records the step."""
        rejected, iterations, linear = 0, 0, 0
        while True:
            result = attempt(dt)
            iterations += result.iterations
            linear += result.linear_iterations
            if result.converged:
                break
            rejected += 1
            dt *= 0.5
            if dt < MIN_DT_FRACTION * dt_courant:
                raise ConvergenceFailure(f"Newton failed to converge down to dt = {dt:.3e} "
                                         f"({result.reason})")
        self.ceiling.record(dt, rejected > 0, target, work=judged_work(iterations, linear))
        return SolvedStep(result=result, dt=dt, rejected=rejected, iterations=iterations, linear_iterations=linear)

    def restore(self, series: dict) -> None:
        """The ceiling a resumed run had at its snapshot, replayed from the run file's time
        series of the steps up to it (dt, rejected_steps, dt_courant, and the work
        newton_iterations + linear_iterations where recorded)."""
        self.ceiling = self._new_ceiling()
        work = None
        if "newton_iterations" in series and "linear_iterations" in series:
            work = list(map(judged_work, series["newton_iterations"], series["linear_iterations"]))
        self.ceiling.replay(series["dt"], series["rejected_steps"],
                            self.courant_multiple * np.asarray(series["dt_courant"], dtype=float), work)
