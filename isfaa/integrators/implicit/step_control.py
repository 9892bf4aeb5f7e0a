"""Step-size ceiling after a rejected implicit step, with exponential back-off.

The implicit step's target is dt = K dt_Courant; a step whose Newton solve fails is cut
(dt/2 until it converges).  Growing straight back to the target makes a run whose target
lies beyond what Newton can solve pay one failed solve (up to ``newton_max_iter``
iterations) on every step: measured on a 1000-particle white dwarf at K = 100, 85 % of the
GMRES iterations went into such repeats.  So after a cut dt is held at the converged value
for ``hold`` steps, then may grow by ``growth`` per step; if that regrowth is rejected, the
next hold is twice as long (up to ``max_hold``), the back-off of congestion control; a
regrowth that reaches the target clears the ceiling and resets the hold.  ``hold = 0``
gives the plain regrowth by ``growth`` per step.  The ceiling is a function of the accepted
steps' (dt, cut or not, target) alone, so a resumed run rebuilds it from its run file
(:meth:`CutCeiling.replay`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class CutCeiling:
    growth: float = 2.0
    hold: int = 2
    max_hold: int = 64
    cap: float | None = None  # largest dt allowed now (None: no ceiling)
    steps_left: int = 0  # steps still held at ``cap``
    next_hold: int = -1  # hold after the next cut (-1: ``hold``)

    def limit(self) -> float:
        """The largest dt the next step may try."""
        if self.cap is None:
            return float("inf")
        return self.cap if self.steps_left > 0 else self.cap * self.growth

    def record(self, dt: float, rejected: bool, target: float) -> None:
        """Update after a step accepted with ``dt`` after ``rejected`` cuts (target: K dt_Courant)."""
        regrowing = self.cap is not None and self.steps_left == 0 and dt > self.cap
        if rejected:
            failed_regrowth = self.cap is not None and self.steps_left == 0
            length = self.hold if self.next_hold < 0 else self.next_hold
            if failed_regrowth and self.hold > 0:
                length = min(max(2 * length, 1), self.max_hold)
            self.cap, self.steps_left, self.next_hold = dt, length, length
            return
        if self.cap is None:
            return
        if self.steps_left > 0:
            self.steps_left -= 1
        elif regrowing:
            self.cap = dt
        if dt >= target * (1.0 - 1e-12):
            self.cap, self.steps_left, self.next_hold = None, 0, -1

    def replay(self, dts, rejected, targets) -> None:
        """Apply ``record`` to a run's accepted steps in order (rows with a NaN dt, such as
        a run file's initial row, are skipped): the state the live run had after them."""
        for dt, cuts, target in zip(dts, rejected, targets):
            if math.isfinite(dt):
                self.record(float(dt), bool(cuts > 0), float(target))
