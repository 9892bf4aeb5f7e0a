"""Implicit-integrator benchmarks (issue 3): speed/accuracy over Courant multiples,
time per step of a 3D box against N, and Morton against random particle order.

Results go to ``bench/results/`` (CSV + PNG) and one line per figure to stdout.
"""
from __future__ import annotations

import csv
import tempfile
import time
from pathlib import Path

import numpy as np

RESULTS = Path("bench/results")

# scene -> (fixed parameters, error columns, Courant multiples); resolutions chosen so the
# whole sweep runs in well under an hour on 2 cores
SWEEPS = {
    "freefall": ({"n": 1000, "t_end": 0.45, "snap_dt": 0.45},
                 ("max_shell_error_to_0.75tc", "max_shell_error_at_0.9tc", "energy_rel_error"),
                 (1, 2, 5, 10, 20, 50, 100, 1000)),
    "sedov": ({"nx": 32, "t_end": 0.1, "snap_dt": 0.1},
              ("shock_radius_rel_error", "l1_density_error", "energy_rel_error"),
              (1, 2, 5, 10, 20, 50)),
}
THETAS = (0.5, 0.6, 1.0)
KRYLOV_KS = {"freefall": (10, 100, 1000), "sedov": (5, 20)}  # Newton-Krylov rows (theta = 0.5)
BLOCK_JACOBI_KS = {"freefall": (5, 10, 20), "sedov": (2, 5, 10, 20)}  # NK + block-Jacobi rows


def _run(scene: str, sets: dict) -> dict:
    from ..run.runner import plan_run, run_simulation

    with tempfile.TemporaryDirectory() as tmp:
        job = plan_run(scene, [sets], Path(tmp) / "run", force=False)
        rec = run_simulation(job, quiet=True)
    row = {"status": rec.meta["status"], "reason": rec.meta["status_reason"]}
    row.update(rec.summary)
    return row


def _sweep_rows(scene: str):
    fixed, errors, ks = SWEEPS[scene]
    base = _run(scene, dict(fixed))
    yield {"scene": scene, "integrator": "explicit", "solver": "", "theta": "", "K": "", **_pick(base, errors)}
    plan = [(theta, "direct", ks) for theta in THETAS] + [(0.5, "newton-krylov", KRYLOV_KS[scene]),
                                                          (0.5, "newton-krylov+block-jacobi", BLOCK_JACOBI_KS[scene])]
    for theta, solver, k_values in plan:
        for k in k_values:
            sets = {**fixed, "integrator": "implicit", "courant_multiple": k, "theta": theta,
                    "jacobian_reuse": "steps", "solver": solver}
            if solver.endswith("+block-jacobi"):
                sets.update(solver="newton-krylov", preconditioner="block-jacobi", krylov_maxiter=200)
            row = _run(scene, sets)
            yield {"scene": scene, "integrator": "implicit", "solver": solver, "theta": theta, "K": k,
                   **_pick(row, errors)}
            if row["status"] != "finished":
                break  # up to failure: larger K is not attempted


def _pick(row: dict, errors) -> dict:
    out = {"status": row["status"], "wall_time": row.get("wall_time"), "steps": row.get("steps"),
           "mean_newton_iterations": row.get("mean_newton_iterations", ""),
           "rejected_steps": row.get("rejected_steps", ""),
           "mean_dt_over_dt_courant": row.get("mean_dt_over_dt_courant", "")}
    for e in errors:
        out[e] = row.get(e, "")
    out["reason"] = row.get("reason", "")
    return out


def _warm_up() -> None:
    """Compile (or load) every numba function the sweep uses, so wall times exclude it."""
    tiny = {"freefall": {"n": 100, "t_end": 0.01, "snap_dt": 0.01},
            "sedov": {"nx": 8, "t_end": 0.001, "snap_dt": 0.001}}
    for scene, sets in tiny.items():
        _run(scene, sets)
        for solver in ("direct", "newton-krylov"):
            _run(scene, {**sets, "integrator": "implicit", "solver": solver})
        _run(scene, {**sets, "integrator": "implicit", "solver": "newton-krylov", "preconditioner": "block-jacobi"})


def bench_speed_accuracy() -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    _warm_up()
    for scene in SWEEPS:
        rows = []
        for row in _sweep_rows(scene):
            rows.append(row)
            print(" ".join(f"{k}={_fmt(v)}" for k, v in row.items() if k != "reason"), flush=True)
        path = RESULTS / f"speed_accuracy_{scene}.csv"
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        _plot_front(scene, rows, SWEEPS[scene][1][0] if scene == "sedov" else SWEEPS[scene][1][1])


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _plot_front(scene: str, rows: list[dict], error: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    series = [(theta, "direct", f"implicit theta={theta}") for theta in THETAS]
    series += [(0.5, "newton-krylov+block-jacobi", "Newton-Krylov + block Jacobi, theta=0.5")]
    for theta, solver, label in series:
        pts = [(abs(float(r[error])), r["wall_time"], r["K"]) for r in rows
               if r["theta"] == theta and r["solver"] == solver and r["status"] == "finished"
               and r[error] != ""]
        if pts:
            e, w, k = zip(*pts)
            ax.plot(e, w, "o-", label=label)
            for xi, yi, ki in pts:
                ax.annotate(f"K={ki}", (xi, yi), fontsize=7)
    ex = [r for r in rows if r["integrator"] == "explicit"]
    if ex:
        ax.plot([abs(float(ex[0][error]))], [ex[0]["wall_time"]], "k*", ms=12, label="explicit KDK")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"|{error}|")
    ax.set_ylabel("wall time [s]")
    ax.set_title(f"{scene}: speed against accuracy")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(RESULTS / f"speed_accuracy_{scene}.png", dpi=120)
    plt.close(fig)


def _box(n: int, seed: int = 3):
    """Perturbed cubic lattice of ideal gas in a periodic unit box, small random velocities."""
    from ..particles.particle_set import Domain, ParticleSet

    side = int(round(n ** (1 / 3)))
    rng = np.random.default_rng(seed)
    axis = (np.arange(side) + 0.5) / side - 0.5
    pos = np.stack([g.ravel() for g in np.meshgrid(axis, axis, axis, indexing="ij")], axis=1)
    pos += 0.05 / side * rng.standard_normal(pos.shape)
    dom = Domain.periodic_box(3, -0.5, 0.5)
    dom.wrap(pos)
    m = len(pos)
    p = ParticleSet(pos, 0.05 * rng.standard_normal((m, 3)), np.full(m, 1.0 / m), np.ones(m),
                    np.ones(m), np.full(m, 1.2 / side))
    return p, dom


def _box_integrator(p, dom, k: float, order: str = "morton", newton=None):
    from ..integrators import SimState, TimestepControl
    from ..integrators.implicit import ImplicitTheta, NewtonOptions
    from ..kernels import get_kernel
    from ..physics.assembly import Physics
    from ..physics.density import consistent_density
    from ..physics.eos import IdealGas
    from ..physics.terms import ArtificialViscosity, Continuity, PressureForce

    kernel = get_kernel("cubic_spline", 3)
    p.rho, p.h = consistent_density(p.pos, p.mass, p.h, kernel, 1.2, dom.box_lengths(), dom.lo)
    phys = Physics(kernel, dom.box_lengths(), IdealGas(5 / 3),
                   (Continuity(), PressureForce(), ArtificialViscosity()))
    integ = ImplicitTheta(phys, dom, TimestepControl(), eta=1.2, courant_multiple=k, theta=0.5,
                          newton=newton or NewtonOptions(reuse="steps"), sort_every=0 if order == "random" else 20)
    state = SimState(p)
    integ.start(state)
    if order == "random":
        perm = np.random.default_rng(0).permutation(p.n)
        p.permute(perm)
        integ._list = None
        integ._ensure_list(p.pos, p.h)
        state.rates, ctx = integ._evaluate(p, integ._list)
        state.eos_state = ctx.eos_state
    return integ, state


# linear-solver set-ups of the box benchmark: name -> (Newton options, largest N to run);
# a fresh PARDISO factorisation costs ~11 s at N = 1e4 and grows ~N^2.4 (110 s per step
# at 1e4 measured on 2026-12-12), so the direct row stops at 3e3
BOX_SOLVERS = {
    "newton-krylov+block-jacobi": (dict(solver="newton-krylov", preconditioner="block-jacobi", reuse="steps"),
                                   30000),
    "direct-pardiso": (dict(solver="direct", reuse="steps"), 3000),
}


def _box_sizes() -> tuple[int, ...]:
    import os

    raw = os.environ.get("ISFAA_BOX_SIZES", "1000,3000,10000,30000")
    return tuple(int(float(x)) for x in raw.split(","))


def bench_implicit_box(sizes=None, steps: int = 20, k: float = 10.0) -> None:
    """Time per implicit step of a 3D ideal-gas box against N for each linear solver,
    the share of residual + Jacobian assembly, and the fitted exponent of N.
    Sizes from ``ISFAA_BOX_SIZES`` (comma-separated), default 1e3, 3e3, 1e4, 3e4."""
    from ..integrators.implicit import NewtonOptions

    sizes = sizes or _box_sizes()
    rows = []
    for label, (opts, n_max) in BOX_SOLVERS.items():
        _time_box(1000, 2, k, NewtonOptions(**opts))  # compile/load numba outside the timing
        per_step = []
        for n in sizes:
            if n > n_max:
                continue
            row = _time_box(n, steps, k, NewtonOptions(**opts))
            row["solver"] = label
            rows.append(row)
            per_step.append((row["n"], row["seconds_per_step"]))
            print(f"implicit box 3D {label} N={row['n']} K={k:g}: {row['seconds_per_step']:.2f} s/step over "
                  f"{steps} steps, Newton {row['newton_per_step']:.1f}/step, GMRES {row['gmres_per_step']:.1f}/step "
                  f"(rows {row['rows']}, nnz {row['nnz']}, fill {100 * row['fill']:.2f} %), "
                  f"residual+Jacobian assembly {100 * row['assembly_share']:.0f} %, "
                  f"linear {100 * row['linear_share']:.0f} % (factorisations {row['factorisations']}, "
                  f"solves {row['solves']})", flush=True)
        if len(per_step) > 1:
            ns, ts = zip(*per_step)
            slope = np.polyfit(np.log(ns), np.log(ts), 1)[0]
            print(f"implicit box {label}: time per step ~ N^{slope:.2f} over N = {ns}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    with (RESULTS / "implicit_box.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["solver", *[c for c in rows[0] if c != "solver"]])
        writer.writeheader()
        writer.writerows(rows)


def _time_box(n: int, steps: int, k: float, newton) -> dict:
    p, dom = _box(n)
    integ, state = _box_integrator(p, dom, k, newton=newton)
    integ.timers.seconds.clear()
    newton_its = gmres_its = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        rec = integ.step(state, np.inf)
        newton_its += rec.extra["newton_iterations"]
        gmres_its += rec.extra["linear_iterations"]
    wall = (time.perf_counter() - t0) / steps
    t = integ.timers.seconds
    linear_keys = ("linear_analysis", "linear_factorize", "linear_solve")
    linear = sum(t.get(key, 0.0) for key in linear_keys)
    assembly = sum(v for key, v in t.items() if key not in linear_keys and key != "neighbours")
    total = sum(t.values())
    st = integ.matrix_stats
    return {"n": state.particles.n, "K": k, "steps": steps, "seconds_per_step": wall,
            "newton_per_step": newton_its / steps, "gmres_per_step": gmres_its / steps,
            "rows": st["matrix_rows"], "nnz": st["matrix_nnz"], "fill": st["matrix_fill"],
            "assembly_share": assembly / total, "linear_share": linear / total,
            "neighbour_share": t.get("neighbours", 0.0) / total,
            "factorisations": integ.solver.factorizations, "solves": integ.solver.solves}


def bench_morton(n: int = 4000, steps: int = 5) -> None:
    """Assembly and factorisation time with Morton against random particle order."""
    for order in ("morton", "random"):
        p, dom = _box(n)
        integ, state = _box_integrator(p, dom, 10.0, order)
        integ.newton = type(integ.newton)(reuse="iteration")
        for _ in range(steps):
            integ.step(state, np.inf)
        t = integ.timers.seconds
        jac = sum(v for key, v in t.items() if key.startswith("jacobian_"))
        print(f"order={order} N={n}: Jacobian assembly {jac:.2f} s, analysis {t.get('linear_analysis', 0):.2f} s, "
              f"factorisation {t.get('linear_factorize', 0):.2f} s, solves {t.get('linear_solve', 0):.2f} s "
              f"over {steps} steps ({integ.solver.factorizations} factorisations)", flush=True)
