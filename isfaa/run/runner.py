"""Drive one simulation: build the scene, step the integrator, write snapshots and run.h5,
record the status; resume a killed run from its last snapshot."""
from __future__ import annotations

import shutil
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..integrators import ExplicitKDK, SimState, TimestepControl
from ..integrators.implicit import ImplicitTheta, NewtonOptions
from ..integrators.state import ConvergenceFailure, NumericalInstability, StepRecord
from ..io.gadget import read_snapshot, snapshot_name, write_snapshot
from ..neighbours.manager import NeighbourManager
from ..params import ParameterError, resolve
from ..physics.eos.base import EOSRangeError
from ..physics.terms.viscosity_switch import make_alpha_switch
from ..scenes import get_scene
from ..scenes.base import Scene, SceneSetup
from .progress import Progress
from .runfile import RUN_FILE, RunRecord, read_run, write_run

SNAP_DIR = "snapshots"
BURN_TOTALS = ("e_nuc", "e_nu")  # erg released by burning, lost to neutrinos (run series)


class RunError(RuntimeError):
    """The run cannot start (bad output directory, nothing to resume, ...)."""


@dataclass
class Job:
    scene: Scene
    values: dict[str, Any]
    out: Path


def plan_run(scene_name: str, layers: list[dict], out: Path, force: bool) -> Job:
    """Validate everything before anything is written."""
    scene = get_scene(scene_name)
    values = resolve(scene.params, layers)
    validate_values(scene, values)
    out = Path(out)
    if (out / RUN_FILE).exists() and not force:
        status = read_run(out).meta.get("status", "unknown")
        hint = "--force to overwrite" + (", --resume to continue" if status == "running" else "")
        raise RunError(f"output directory '{out}' already holds a run (status {status}); use {hint}")
    if out.exists() and not out.is_dir():
        raise RunError(f"output path '{out}' exists and is not a directory")
    return Job(scene, values, out)


def validate_values(scene: Scene, values: dict) -> None:
    """ParameterError for combinations the per-parameter checks let through: solver and
    preconditioner, the alpha switch's range, and the scene's own (e.g. a white dwarf
    above the limiting mass).  Shared by ``isfaa run`` and campaign planning."""
    _newton_options(values)
    try:
        make_alpha_switch(values["alpha_switch"], values["alpha"], values["alpha_min"])
    except ValueError as err:
        raise ParameterError(str(err)) from None
    scene.validate(values)


def _newton_options(values: dict) -> NewtonOptions:
    try:
        return NewtonOptions(tol=values["newton_tol"], max_iter=values["newton_max_iter"], solver=values["solver"],
                             reuse=values["jacobian_reuse"], krylov_maxiter=values["krylov_maxiter"],
                             krylov_forcing=values["krylov_forcing"], krylov_tol=values["krylov_tol"],
                             preconditioner=values["preconditioner"], predictor=values["newton_predictor"],
                             rate_abort=values["newton_rate_abort"],
                             merit=values["newton_merit"], min_iter=values["newton_min_iter"],
                             max_age=values["jacobian_max_age"])
    except ValueError as err:
        raise ParameterError(str(err)) from None


def make_integrator(setup: SceneSetup, values: dict):
    control = TimestepControl(courant=values["courant"], force_factor=values["force_factor"],
                              alpha=values["alpha"], beta=values["beta"],
                              diffusion_factor=values.get("diffusion_factor", TimestepControl.diffusion_factor))
    if values["integrator"] == "implicit":
        newton = _newton_options(values)
        return ImplicitTheta(physics=setup.physics, domain=setup.domain, control=control, eta=values["eta"],
                             courant_multiple=values["courant_multiple"], theta=values["theta"],
                             scheme=values["implicit_scheme"], energy=values["implicit_energy"], newton=newton,
                             skin=values["skin"], skin_safety=values["skin_safety"],
                             sort_every=values["sort_every"], dt_growth=values["dt_growth"],
                             cut_hold=values["cut_hold"], regrowth_work_ratio=values["regrowth_work_ratio"])
    manager = NeighbourManager(domain=setup.domain, skin=values["skin"], sort_every=values["sort_every"])
    return ExplicitKDK(physics=setup.physics, domain=setup.domain, control=control, eta=values["eta"],
                       neighbours=manager)


def run_simulation(job: Job, *, force: bool = False, quiet: bool = True, resume: bool = False) -> RunRecord:
    """Run (or resume) ``job`` to t_end; return the final run record."""
    setup = job.scene.build(job.values)
    integ = make_integrator(setup, job.values)
    if resume:
        rec, state = _resume_state(job, setup)
        integ.restore_step_control(rec.series)  # e.g. the implicit step ceiling after cuts
    else:
        _prepare_directory(job.out, force)
        rec = _new_record(job, setup)
        state = SimState(setup.particles)
    integ.start(state)
    switch = setup.physics.viscosity_switch
    if switch is not None and state.particles.alpha is None:
        switch.initialise(state.particles, state.rates)
    if not resume:
        first = _initial_record(state)
        if setup.physics.burning is not None:
            first.extra.update({key: 0.0 for key in BURN_TOTALS})
        rec.append(_row(job, setup, state, first))
        _snapshot(job, setup, state, rec, 0)
    return _evolve(job, setup, integ, state, rec, quiet)


def _evolve(job, setup, integ, state, rec, quiet) -> RunRecord:
    v = job.values
    switch = setup.physics.viscosity_switch
    t_end, snap_dt = v["t_end"], v["snap_dt"]
    wall0 = time.perf_counter() - float(rec.summary.get("wall_time", 0.0))
    next_index = len(rec.snapshots)
    progress = Progress(t_end, state.time, disable=quiet)
    # energy the scene's sources (accretion loads) added: E_tot - E_tot(0) - e_sources is the integrator's drift
    sources = rec.series.get("e_sources")
    e_sources = float(sources[-1]) if sources is not None and len(sources) else 0.0
    # burning: nuclear energy released and neutrino energy lost so far (erg); E_tot - e_nuc + e_nu is conserved
    burned = {key: float(rec.series[key][-1]) for key in BURN_TOTALS} if setup.physics.burning is not None else {}
    try:
        while state.time < t_end * (1 - 1e-12):
            if state.step >= v["max_steps"]:
                return _finish(job, setup, integ, state, rec, wall0, "failed", f"max_steps={v['max_steps']} reached")
            t_snap = min(next_index * snap_dt, t_end)
            step = integ.step(state, t_snap - state.time)
            stop = job.scene.stop_reason(setup, state.particles, state.time, v)
            if job.scene.apply_sources(setup, state, step.dt, v, final=bool(stop)):
                integ.refresh(state)
                loaded = _energies_now(step, state)  # the row holds the state after the load
                e_sources += loaded.e_tot - step.e_tot
                step = loaded
            if switch is not None:  # operator-split alpha update (isfaa.physics.terms.viscosity_switch)
                switch.advance(state.particles, state.rates, state.eos_state, step.dt)
            step.extra["e_sources"] = e_sources
            for key in burned:
                burned[key] += step.extra.pop(f"{key}_step", 0.0)
                step.extra[key] = burned[key]
            rec.append(_row(job, setup, state, step, time.perf_counter() - wall0))
            progress.update(state.time, state.step)
            if stop or state.time >= t_snap * (1 - 1e-12) or state.time >= t_end * (1 - 1e-12):
                rec.summary["wall_time"] = time.perf_counter() - wall0
                _snapshot(job, setup, state, rec, next_index)
                next_index += 1
            if stop:  # a scene threshold: the run's goal, not a failure
                return _finish(job, setup, integ, state, rec, wall0, "finished",
                               f"stopped at t = {state.time:.6g} s (step {state.step}): {stop}")
    except ConvergenceFailure as err:
        return _finish(job, setup, integ, state, rec, wall0, "unconverged", f"step {state.step + 1}: {err}")
    except (NumericalInstability, EOSRangeError) as err:  # an EOS range error here is the run's doing
        return _finish(job, setup, integ, state, rec, wall0, "unstable", f"step {state.step + 1}: {err}")
    finally:
        progress.close()
    return _finish(job, setup, integ, state, rec, wall0, "finished", "")


def _finish(job, setup, integ, state, rec, wall0, status, reason) -> RunRecord:
    rec.meta["status"], rec.meta["status_reason"] = status, reason
    # the step that ended the run (the one that failed, or the last one) and its start time
    rec.meta["status_step"] = state.step + (status in ("unstable", "unconverged"))
    rec.meta["status_time"] = state.time
    series = rec.arrays()
    summary = {"wall_time": time.perf_counter() - wall0, "steps": state.step, "t_final": state.time,
               "n_snapshots": len(rec.snapshots), "neighbour_builds": integ.neighbour_builds}
    summary.update({f"time_{k}": s for k, s in integ.timers.seconds.items()})
    summary.update(getattr(integ, "matrix_stats", {}))
    if "newton_iterations" in series:
        steps = series["newton_iterations"][1:]
        summary.update({"mean_newton_iterations": float(np.nanmean(steps)) if steps.size else 0.0,
                        "rejected_steps": int(np.nansum(series["rejected_steps"][1:])),
                        "mean_dt_over_dt_courant": float(np.nanmean(series["dt_over_dt_courant"][1:]))})
    if status == "finished":
        summary.update(job.scene.summary(setup, state.particles, state.time, series, job.values))
    rec.summary.update(summary)
    write_run(job.out, rec)
    return rec


def _prepare_directory(out: Path, force: bool) -> None:
    if force and (out / RUN_FILE).exists():
        (out / RUN_FILE).unlink()
        shutil.rmtree(out / SNAP_DIR, ignore_errors=True)
    (out / SNAP_DIR).mkdir(parents=True, exist_ok=True)


def _new_record(job: Job, setup: SceneSetup) -> RunRecord:
    physics = setup.physics
    meta = {
        "scene": job.scene.name, "isfaa_version": __version__, "integrator": job.values["integrator"],
        "scheme": (f"implicit_{job.values['implicit_scheme']}" if job.values["integrator"] == "implicit"
                   else "explicit_kdk"),
        "kernel": physics.kernel.name,
        "eos": physics.eos.name if physics.eos is not None else "none",
        "physics": ",".join(physics.names), "dim": physics.kernel.dim,
        "n_particles": setup.particles.n, "units": setup.units.system,
        "status": "running", "status_reason": "", "status_step": 0, "status_time": 0.0,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    return RunRecord(meta, dict(job.values))


def _energies_now(step: StepRecord, state: SimState) -> StepRecord:
    """``step`` with the energies and momentum of the particles as they are now (after a
    source changed them; the potential from the re-evaluated rates)."""
    p = state.particles
    e_pot = 0.5 * float(np.sum(p.mass * state.rates.potential))
    return replace(step, e_kin=p.kinetic_energy(), e_int=p.internal_energy(), e_pot=e_pot,
                   momentum=p.momentum(), extra=dict(step.extra))


def _initial_record(state: SimState) -> StepRecord:
    p = state.particles
    e_pot = 0.5 * float(np.sum(p.mass * state.rates.potential))
    nan = float("nan")
    return StepRecord(t=state.time, dt=0.0, dt_courant=nan, dt_cfl=nan, dt_force=nan, dt_density=nan,
                      e_kin=p.kinetic_energy(), e_int=p.internal_energy(), e_pot=e_pot, momentum=p.momentum(),
                      extra={"e_sources": 0.0})


def _row(job, setup, state, step: StepRecord, wall: float = 0.0) -> dict[str, float]:
    mom = np.zeros(3)
    mom[: len(step.momentum)] = step.momentum
    row = {"t": step.t, "dt": step.dt, "dt_courant": step.dt_courant, "dt_cfl": step.dt_cfl,
           "dt_force": step.dt_force, "dt_density": step.dt_density, "dt_diffusion": step.dt_diffusion,
           "dt_over_dt_courant":
           step.dt / step.dt_courant if step.dt_courant > 0 else float("nan"),
           "e_kin": step.e_kin, "e_int": step.e_int, "e_pot": step.e_pot, "e_tot": step.e_tot,
           "momentum_x": mom[0], "momentum_y": mom[1], "momentum_z": mom[2],
           "mass": float(np.sum(state.particles.mass)), "wall": wall}
    row.update(step.extra)
    row.update(job.scene.diagnostics(setup, state.particles, state.time, job.values))
    return row


def _snapshot(job, setup, state, rec: RunRecord, index: int) -> None:
    name = snapshot_name(index)
    extra = {}
    if state.eos_state is not None:
        extra["Pressure"] = state.eos_state.pressure
        if state.eos_state.temperature is not None:
            extra["Temperature"] = state.eos_state.temperature
    if setup.physics.gravity is not None and state.rates is not None:
        extra["Potential"] = state.rates.potential  # GADGET-2's optional blocks; E_pot = 1/2 sum m Potential
        extra["Acceleration"] = state.rates.acc     # every term's, as the integrator evaluated it at this state
    if state.particles.alpha is not None:
        extra["ViscosityAlpha"] = state.particles.alpha
        extra["VelocityDivergence"] = state.particles.div_v
    extra.update(job.scene.snapshot_fields(setup, state.particles))
    burning = setup.physics.burning
    write_snapshot(job.out / SNAP_DIR / name, state.particles, setup.domain, state.time,
                   units=setup.units, extra=extra, species=None if burning is None else burning.species)
    rec.snapshots.append((index, state.time, f"{SNAP_DIR}/{name}"))
    write_run(job.out, rec)


def _resume_state(job: Job, setup: SceneSetup) -> tuple[RunRecord, SimState]:
    rec = read_run(job.out)
    if rec.meta.get("status") != "running":
        raise RunError(f"run in '{job.out}' has status {rec.meta.get('status')}; only a killed "
                       "(still 'running') run can be resumed")
    if not rec.snapshots:
        raise RunError(f"run in '{job.out}' has no snapshot to resume from")
    _, t_snap, fname = rec.snapshots[-1]
    for stale in list(job.out.glob(".*.tmp-*")) + list((job.out / SNAP_DIR).glob(".*.tmp-*")):
        stale.unlink()  # temporary files of writes the kill interrupted
    snap = read_snapshot(job.out / fname)
    if "ViscosityAlpha" in snap.extra:  # switch state: resume exactly where the snapshot left it
        snap.particles.alpha = np.array(snap.extra["ViscosityAlpha"], dtype=float)
        snap.particles.div_v = np.array(snap.extra["VelocityDivergence"], dtype=float)
    if snap.particles.xmass is not None and setup.physics.burning is not None:  # burning: the EOS's Y_e, abar
        snap.particles.ye, snap.particles.abar, _ = setup.physics.burning.moments(snap.particles.xmass)
    job.scene.resume(setup, snap)
    rec.truncate(t_snap)
    steps = len(rec.series["t"]) - 1
    return rec, SimState(snap.particles, time=snap.time, step=steps)


def plan_resume(out: Path) -> Job:
    """Rebuild the job of a killed run from its run.h5 (parameters as resolved then)."""
    out = Path(out)
    if not (out / RUN_FILE).is_file():
        raise RunError(f"'{out}' holds no {RUN_FILE} to resume")
    rec = read_run(out)
    scene = get_scene(rec.meta["scene"])
    return Job(scene, resolve(scene.params, [rec.parameters]), out)
