"""The step-size ceiling after a cut (isfaa/integrators/implicit/step_control.py)."""
import numpy as np
import pytest

from isfaa.integrators.implicit.step_control import CutCeiling, judged_work, landing_step


def _drive(ceiling, solvable, target, steps):
    """Emulate ImplicitTheta.step: try min(target, limit), halve until dt <= solvable.
    Returns the dts tried, the total rejections and the run file's columns (dt,
    rejected_steps, target; first row the initial row, NaN) with the live ceiling state
    (cap, steps_left, next_hold, limit) after each step."""
    tried, rejections = [], 0
    trace = {"dt": [np.nan], "rejected": [np.nan], "target": [np.nan], "state": []}
    for _ in range(steps):
        dt = min(target, ceiling.limit())
        rejected = 0
        while dt > solvable:
            tried.append(dt)
            dt *= 0.5
            rejected += 1
        tried.append(dt)
        rejections += rejected
        ceiling.record(dt, rejected > 0, target)
        trace["dt"].append(dt), trace["rejected"].append(rejected), trace["target"].append(target)
        trace["state"].append((ceiling.cap, ceiling.steps_left, ceiling.next_hold, ceiling.limit()))
    return tried, rejections, trace


def test_no_ceiling_before_a_cut():
    c = CutCeiling()
    assert c.limit() == float("inf")
    c.record(1.0, False, 1.0)
    assert c.limit() == float("inf")


def test_unsolvable_target_costs_log_many_failures_with_backoff():
    # Target 4, Newton converges only up to dt = 1: without back-off (hold = 0) every step
    # after the first re-tries dt = 2 and fails (2 + 63 rejections); with hold 2, doubling,
    # the regrowths at steps 4, 9, 18 and 35 fail (holds of 2, 4, 8, 16 steps before them,
    # 32 after the last): 2 + 4 rejections in 64 steps.
    _, plain, _ = _drive(CutCeiling(growth=2.0, hold=0), 1.0, 4.0, 64)
    _, backoff, _ = _drive(CutCeiling(growth=2.0, hold=2), 1.0, 4.0, 64)
    assert plain == 2 + 63
    assert backoff == 2 + 4


def test_regrowth_reaches_the_target_and_clears_the_ceiling():
    c = CutCeiling(growth=2.0, hold=2)
    c.record(0.25, True, 1.0)        # cut from 1 to 0.25
    assert c.limit() == 0.25
    for _ in range(2):               # held for two steps
        c.record(0.25, False, 1.0)
    assert c.limit() == 0.5          # then grows by 2 per step
    c.record(0.5, False, 1.0)
    assert c.limit() == 1.0
    c.record(1.0, False, 1.0)        # reached the target: no ceiling, hold reset
    assert c.limit() == float("inf") and c.next_hold == -1


def test_failed_regrowth_doubles_the_hold_up_to_max():
    c = CutCeiling(growth=2.0, hold=2, max_hold=8)
    c.record(0.5, True, 1.0)
    assert c.steps_left == 2
    holds = []
    for _ in range(4):
        while c.steps_left:
            c.record(0.5, False, 1.0)
        c.record(0.5, True, 1.0)     # the regrowth to 1.0 was cut back to 0.5
        holds.append(c.steps_left)
    assert holds == [4, 8, 8, 8]


def test_snapshot_limited_step_does_not_count_as_regrowth():
    c = CutCeiling(growth=2.0, hold=0)
    c.record(0.5, True, 1.0)
    c.record(0.3, False, 1.0)        # shortened by an output time, below the ceiling
    assert c.cap == 0.5 and c.limit() == 1.0


@pytest.mark.parametrize("hold", [0, 3])
def test_hold_zero_is_plain_regrowth(hold):
    c = CutCeiling(growth=2.0, hold=hold)
    c.record(0.5, True, 1.0)
    assert c.limit() == (1.0 if hold == 0 else 0.5)


def test_replay_of_a_run_file_restores_the_live_ceiling_after_every_step():
    # a resumed run must try the dt the uninterrupted run would have tried: held, regrowing
    # or back-off doubled; replaying any prefix of the recorded steps gives the live state
    _, _, run = _drive(CutCeiling(growth=2.0, hold=2), 1.0, 4.0, 40)
    dts, cuts, targets = (np.array(run[k], dtype=float) for k in ("dt", "rejected", "target"))
    for k in range(1, len(run["state"]) + 1):
        c = CutCeiling(growth=2.0, hold=2)
        c.replay(dts[:k + 1], cuts[:k + 1], targets[:k + 1])
        assert (c.cap, c.steps_left, c.next_hold, c.limit()) == run["state"][k - 1]


def test_implicit_integrator_restores_its_ceiling_from_a_run_series(tmp_path):
    from isfaa.run.runner import make_integrator, plan_run

    job = plan_run("freefall", [{"n": 300, "integrator": "implicit", "courant_multiple": 4.0}], tmp_path / "r", force=False)
    integ = make_integrator(job.scene.build(job.values), job.values)
    dt_courant = 0.01
    series = {"dt": np.array([np.nan, 0.01, 0.01]), "rejected_steps": np.array([np.nan, 2.0, 0.0]),
              "dt_courant": np.array([np.nan, dt_courant, dt_courant])}
    integ.restore_step_control(series)
    # cut from 4 dt_C to 1 dt_C, then one of the two held steps done: one more step held at 0.01
    assert integ.step_size.ceiling.limit() == pytest.approx(0.01)
    assert integ.step_size.ceiling.steps_left == 1


def test_uneconomic_regrowth_returns_to_the_held_dt_and_doubles_the_hold():
    # the 2000-particle white dwarf at K = 1000: held 0.75 s steps ~40 GMRES, the converged
    # regrowth to 1.5 s 460 (6x the work per simulated second); here in units of 0.5
    c = CutCeiling(growth=2.0, hold=2, work_ratio=1.0)
    c.record(0.5, True, 4.0, work=500)       # cut from 4 to 0.5
    c.record(0.5, False, 4.0, work=40)
    c.record(0.5, False, 4.0, work=40)       # held twice: 80 iterations per unit time
    assert c.limit() == 1.0 and c.held_rate == 80.0
    c.record(1.0, False, 4.0, work=460)      # converged, but 460 per unit time
    assert (c.cap, c.steps_left, c.limit()) == (0.5, 4, 0.5)
    for _ in range(4):
        c.record(0.5, False, 4.0, work=40)
    c.record(1.0, False, 4.0, work=70)       # 70 per unit time: cheaper than held, kept
    assert c.cap == 1.0 and c.limit() == 2.0


def test_work_ratio_zero_keeps_every_converged_regrowth():
    c = CutCeiling(growth=2.0, hold=2)
    c.record(0.5, True, 4.0, work=500)
    c.record(0.5, False, 4.0, work=40)
    c.record(0.5, False, 4.0, work=40)
    c.record(1.0, False, 4.0, work=460)
    assert c.cap == 1.0 and c.limit() == 2.0


def test_a_regrowth_to_the_target_that_does_not_pay_keeps_the_ceiling():
    c = CutCeiling(growth=2.0, hold=1, work_ratio=1.0)
    c.record(1.0, True, 2.0, work=300)
    c.record(1.0, False, 2.0, work=30)
    c.record(2.0, False, 2.0, work=200)      # reached the target at 100 per unit time against 30
    assert c.cap == 1.0 and c.steps_left == 2


def _drive_with_work(ceiling, solvable, target, steps, cost):
    """As ``_drive``, with Newton converging up to ``solvable(step)``, each attempt's work
    ``cost(dt)`` (failed attempts included in the step's work) and the run file's work column."""
    trace = {"dt": [np.nan], "rejected": [np.nan], "target": [np.nan], "work": [np.nan], "state": []}
    for step in range(steps):
        dt = min(target, ceiling.limit())
        rejected, work = 0, 0.0
        while dt > solvable(step):
            work += cost(dt)
            dt *= 0.5
            rejected += 1
        work += cost(dt)
        ceiling.record(dt, rejected > 0, target, work=work)
        for k, v in (("dt", dt), ("rejected", rejected), ("target", target), ("work", work)):
            trace[k].append(v)
        trace["state"].append((ceiling.cap, ceiling.steps_left, ceiling.next_hold, ceiling.held_rate,
                               ceiling.limit()))
    return trace


def test_replay_with_work_restores_the_live_ceiling_after_every_step():
    # the first step converges only at dt = 1, every later one up to 2, where it does not pay:
    # the regrowths to 2 converge and are undone, after holds of 2, 4, 8, 16 steps at 1
    cost = lambda dt: 40.0 if dt <= 1.0 else 460.0
    run = _drive_with_work(CutCeiling(growth=2.0, hold=2, work_ratio=1.0), lambda step: 1.0 if step == 0 else 2.0,
                           8.0, 40, cost)
    assert [k for k, dt in enumerate(run["dt"][1:]) if dt == 2.0] == [3, 8, 17, 34]
    assert set(run["dt"][1:]) == {1.0, 2.0}
    cols = {k: np.array(run[k], dtype=float) for k in ("dt", "rejected", "target", "work")}
    for k in range(1, len(run["state"]) + 1):
        c = CutCeiling(growth=2.0, hold=2, work_ratio=1.0)
        c.replay(cols["dt"][:k + 1], cols["rejected"][:k + 1], cols["target"][:k + 1], cols["work"][:k + 1])
        assert (c.cap, c.steps_left, c.next_hold, c.held_rate, c.limit()) == run["state"][k - 1]


def test_implicit_integrator_replays_the_work_of_a_run_series(tmp_path):
    from isfaa.run.runner import make_integrator, plan_run

    job = plan_run("freefall", [{"n": 300, "integrator": "implicit", "courant_multiple": 4.0,
                                 "regrowth_work_ratio": 1.0}], tmp_path / "r", force=False)
    integ = make_integrator(job.scene.build(job.values), job.values)
    nan = np.nan
    # cut to 1 dt_C, held twice at 10 iterations per step, regrowth to 2 dt_C at 50: undone
    series = {"dt": np.array([nan, 0.01, 0.01, 0.01, 0.02]), "rejected_steps": np.array([nan, 2.0, 0, 0, 0]),
              "dt_courant": np.full(5, 0.01), "newton_iterations": np.array([nan, 9.0, 2, 2, 5]),
              "linear_iterations": np.array([nan, 40.0, 8, 8, 45])}
    integ.restore_step_control(series)
    assert integ.step_size.ceiling.limit() == pytest.approx(0.01) and integ.step_size.ceiling.steps_left == 4


def test_a_held_step_at_one_newton_iteration_does_not_judge_the_regrowth():
    """A held step that took one Newton iteration (the floor with newton_min_iter = 1) has no
    work rate to judge a regrowth by: 1 + 1 iterations per held 1.65 dt_Courant made every
    regrowth to 3.3 dt_Courant (2 + 3) look 1.25x dearer, and the 1e4 ignition star stayed
    held for 160 steps."""
    assert judged_work(1.0, 1.0) is None and judged_work(0.0, 0.0) is None
    assert judged_work(2.0, 3.0) == 5.0
    c = CutCeiling(growth=2.0, hold=2, work_ratio=1.0)
    c.record(1.0, True, 8.0, work=judged_work(6, 24))   # cut from 2 to 1
    c.record(1.0, False, 8.0, work=judged_work(1, 1))
    c.record(1.0, False, 8.0, work=judged_work(1, 1))   # held twice at the floor: no rate
    assert c.held_rate is None and c.limit() == 2.0
    c.record(2.0, False, 8.0, work=judged_work(2, 3))   # kept: the cap grows
    assert c.cap == 2.0 and c.limit() == 4.0
    # with a held step above the floor the same regrowth is judged, and undone
    d = CutCeiling(growth=2.0, hold=2, work_ratio=1.0)
    d.record(1.0, True, 8.0, work=judged_work(6, 24))
    d.record(1.0, False, 8.0, work=judged_work(2, 1))
    d.record(1.0, False, 8.0, work=judged_work(2, 1))   # 3 per unit time
    d.record(2.0, False, 8.0, work=judged_work(4, 6))   # 5 per unit time: dearer
    assert d.cap == 1.0 and d.steps_left == 4


@pytest.mark.parametrize("dt, limit, expected", [
    (0.3745, 1.5, 0.375),      # 4 steps of 0.375 (0.13 % longer) instead of 4 x 0.3745 and a 2 ms sliver
    (0.375, 1.5 - 0.75, 0.375),  # divides the interval already
    (0.2, 0.15, 0.15),         # the output time is nearer than dt
    (0.3, 1.0, 0.3),           # 3 x 0.3 + 0.1: landing would need 11 % longer steps, more than 2 %
    (0.5, 1.01, 0.505),        # 2 steps, 1 % longer
    (0.5, np.inf, 0.5),        # no output ahead (the benchmarks step with dt_limit = inf)
])
def test_landing_step_avoids_a_sliver_before_the_output_time(dt, limit, expected):
    assert landing_step(dt, limit) == pytest.approx(expected, rel=1e-14)


def test_landing_steps_reach_the_output_time_exactly():
    # taken one after the other from t = 0, the steps end on the output time to round-off
    t, dt, t_out, steps = 0.0, 0.3745, 1.5, 0
    while t < t_out * (1 - 1e-12):
        t += landing_step(dt, t_out - t)
        steps += 1
    assert steps == 4 and t == pytest.approx(t_out, rel=1e-15)
