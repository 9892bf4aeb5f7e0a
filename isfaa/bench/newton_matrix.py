"""How good is the analytic Newton matrix of a white-dwarf step, and how hard is the solve?

For a relaxed white dwarf and a step dt = K dt_Courant of the implicit theta-method, the
Newton system is F(y) = 0 with the exact Jacobian J = dF/dy (probed by central finite
differences of the full residual, far-field tree gravity included) and the analytic,
first-ring matrix A that preconditions GMRES (``ImplicitTheta``: hydro terms, Omega
derivatives, near-field gravity).  Per K this measures

* the relative error |A v - J v| / |J v| for random velocities, the homologous radial
  velocity field v = r / R, random u and random rho perturbations (scaled unknowns);
* GMRES iterations on the FD operator J to relative residuals 1e-1 and 1e-3 (restart 200),
  preconditioned by block-Jacobi, block symmetric Gauss-Seidel, PARDISO's factorisation
  of A and aggregation multigrid on A (``multigrid.py``): what one Newton
  iteration costs at that K;
* with ISFAA_NM_EIG=1 (dense, N <= ~1500): the eigenvalue of smallest modulus and the most
  negative real eigenvalue of J and of A.  A negative real eigenvalue of I - theta dt D
  means a linearly growing mode with theta dt sigma > 1: the step straddles an instability.

  isfaa bench newton_matrix                  # N = 1000, K = 10, 100
  ISFAA_NM_N=2000 ISFAA_NM_K=10,50 ISFAA_NM_KERNEL=wendland_c2 ISFAA_NM_EIG=1 isfaa bench newton_matrix
  ISFAA_NM_PRECOND=sgs,amg ...               # only these preconditioners (bj, sgs, pardiso, amg)
  ISFAA_NM_RELAX_TOL=5e-6 ...                # the model's relax_tol (default: the scene's)

Writes ``bench/results/newton_matrix.csv`` (``newton_matrix_<kernel>.csv`` with ISFAA_NM_KERNEL).
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

RESULTS = Path("bench/results")
COLUMNS = ("n", "kernel", "K", "dt", "err_random_v", "err_radial_v", "err_random_u", "err_random_rho",
           "gmres_bj_1e-1", "gmres_bj_1e-3", "gmres_sgs_1e-1", "gmres_sgs_1e-3", "gmres_pardiso_1e-1", "gmres_pardiso_1e-3",
           "gmres_amg_1e-1", "gmres_amg_1e-3",
           "min_abs_eig_exact", "min_real_eig_exact", "min_abs_eig_analytic", "min_real_eig_analytic")
GMRES_RESTART = 200
PRECONDITIONERS = (("bj", "block-jacobi"), ("sgs", "block-sgs"), ("pardiso", "pardiso"), ("amg", "block-amg"))


def _step_system(integ, state, dt):
    """The step's residual over a list frozen around y0 (``StepResidual``, what
    ``ImplicitTheta._attempt`` solves), F(y0), the analytic Newton matrix at y0, its
    pattern owner, y0 and the residual scales."""
    from ..integrators.implicit import theta as th

    p0 = state.particles
    integ._ensure_list(p0.pos, p0.h)
    residual = th.StepResidual(integ, state, dt, integ._list)
    y0 = th._pack(p0).ravel()
    f = residual(y0)
    jac = integ._jac
    jac.zero()
    integ.physics.add_jacobian(residual.ctx, jac, dt * integ.theta, integ.timers)
    scale = th._scales(p0, state.eos_state, state.rates, dt).ravel()
    return residual, f, jac.newton_matrix(dt * integ.theta), jac, y0, scale


def started_integrator(setup, values):
    """The run's implicit integrator, started on (a copy of) the scene's particles, with a
    viscosity switch initialised as a run does: (integrator, state)."""
    from ..integrators import SimState
    from ..run.runner import make_integrator

    integ = make_integrator(setup, values)
    state = SimState(setup.particles.copy())
    integ.start(state)
    switch = setup.physics.viscosity_switch
    if switch is not None:
        switch.initialise(state.particles, state.rates)
    return integ, state


def _probe_errors(residual, a, y, scale, p, rng) -> dict:
    n, nvar = p.n, p.dim + 2
    r = p.pos - np.average(p.pos, axis=0, weights=p.mass)
    modes = {}
    v = np.zeros((n, nvar)); v[:, :3] = rng.normal(size=(n, 3)); modes["err_random_v"] = v  # noqa: E702
    v = np.zeros((n, nvar)); v[:, :3] = r / np.max(np.linalg.norm(r, axis=1)); modes["err_radial_v"] = v  # noqa: E702
    v = np.zeros((n, nvar)); v[:, 3] = rng.normal(size=n); modes["err_random_u"] = v  # noqa: E702
    v = np.zeros((n, nvar)); v[:, 4] = rng.normal(size=n); modes["err_random_rho"] = v  # noqa: E702
    out = {}
    for name, v in modes.items():
        step = 1e-7 * v.ravel() * scale
        jv = (residual(y + step) - residual(y - step)) / 2e-7 / scale
        av = (a @ (v.ravel() * scale)) / scale
        out[name] = float(np.linalg.norm(av - jv) / np.linalg.norm(jv))
    return out


def _gmres_iterations(matvec, rhs, precond, size) -> tuple[float, float]:
    hist = []
    spla.gmres(spla.LinearOperator((size, size), matvec=matvec), rhs, M=precond, rtol=1e-3,
               restart=GMRES_RESTART, maxiter=1, callback=hist.append, callback_type="pr_norm")
    h = np.array(hist)

    def first(t):
        return float(np.argmax(h < t) + 1) if np.any(h < t) else float("nan")  # nan: not reached
    return first(1e-1), first(1e-3)


def _eigen(residual, a, y, scale) -> dict:
    import scipy.linalg as sla

    size = y.size
    exact = np.empty((size, size))
    for k in range(size):
        e = np.zeros(size)
        e[k] = 1e-7 * scale[k]
        exact[:, k] = (residual(y + e) - residual(y - e)) / (2e-7 * scale[k])
    out = {}
    for name, m in (("exact", exact), ("analytic", a.toarray())):
        w = sla.eigvals(m * scale[None, :] / scale[:, None])
        out[f"min_abs_eig_{name}"] = float(np.min(np.abs(w)))
        out[f"min_real_eig_{name}"] = float(np.min(w.real[np.abs(w.imag) < 1e-9]))
    return out


def bench_newton_matrix() -> None:
    from ..integrators.implicit.linear import make_linear_solver
    from ..integrators.implicit.newton import fd_matvec
    from ..run.runner import plan_run
    from ..timing import Timers

    n = int(float(os.environ.get("ISFAA_NM_N", "1000")))
    ks = [float(k) for k in os.environ.get("ISFAA_NM_K", "10,100").split(",") if k]
    sets = {"n": n, "integrator": "implicit", "solver": "newton-krylov"}
    if os.environ.get("ISFAA_NM_KERNEL"):
        sets["kernel"] = os.environ["ISFAA_NM_KERNEL"]
    if os.environ.get("ISFAA_NM_RELAX_TOL"):
        sets["relax_tol"] = float(os.environ["ISFAA_NM_RELAX_TOL"])
    eig = os.environ.get("ISFAA_NM_EIG", "") == "1"
    labels = os.environ.get("ISFAA_NM_PRECOND", "bj,sgs,pardiso,amg").split(",")
    known = [label for label, _ in PRECONDITIONERS]
    if not set(labels) <= set(known):
        raise ValueError(f"ISFAA_NM_PRECOND: unknown {sorted(set(labels) - set(known))}; allowed: {', '.join(known)}")
    rows = []
    for k in ks:
        job = plan_run("white_dwarf", [{**sets, "courant_multiple": k}], RESULTS / "newton_matrix_run", force=True)
        integ, state = started_integrator(job.scene.build(job.values), job.values)
        dt = k * integ.courant_dt(state)[0]
        residual, f, a, jac, y, scale = _step_system(integ, state, dt)
        row = {"n": n, "kernel": job.values["kernel"], "K": k, "dt": dt}
        row.update(_probe_errors(residual, a, y, scale, state.particles, np.random.default_rng(1)))
        matvec = fd_matvec(residual, y, f, scale)
        for label, kind in PRECONDITIONERS:
            if label not in labels:
                row[f"gmres_{label}_1e-1"] = row[f"gmres_{label}_1e-3"] = float("nan")
                continue
            solver = make_linear_solver(Timers(), kind, a.shape[0] // n)
            solver.factorize(a, jac)
            m = spla.LinearOperator(a.shape, matvec=lambda r, s=solver: s.solve(r * scale) / scale)
            row[f"gmres_{label}_1e-1"], row[f"gmres_{label}_1e-3"] = _gmres_iterations(matvec, -f / scale, m, y.size)
        if eig:
            row.update(_eigen(residual, a, y, scale))
        rows.append(row)
        print(f"newton matrix n={n} {row['kernel']} K={k:g} (dt {dt:.3g} s): |A v - J v|/|J v| random v "
              f"{row['err_random_v']:.2e}, radial v {row['err_radial_v']:.2e}, random u {row['err_random_u']:.1e}, "
              f"random rho {row['err_random_rho']:.1e}; GMRES to 1e-1/1e-3: block-Jacobi "
              f"{row['gmres_bj_1e-1']:g}/{row['gmres_bj_1e-3']:g}, block SGS {row['gmres_sgs_1e-1']:g}/"
              f"{row['gmres_sgs_1e-3']:g}, PARDISO {row['gmres_pardiso_1e-1']:g}/"
              f"{row['gmres_pardiso_1e-3']:g}, block AMG {row['gmres_amg_1e-1']:g}/{row['gmres_amg_1e-3']:g} "
              f"(nan: not within {GMRES_RESTART} or not run)"
              + (f"; min |eig| exact {row['min_abs_eig_exact']:.3g} (min real {row['min_real_eig_exact']:.3g}), "
                 f"analytic {row['min_abs_eig_analytic']:.3g} (min real {row['min_real_eig_analytic']:.3g})"
                 if eig else ""), flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    name = f"newton_matrix_{os.environ['ISFAA_NM_KERNEL']}.csv" if os.environ.get("ISFAA_NM_KERNEL") else "newton_matrix.csv"
    with open(RESULTS / name, "w", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
