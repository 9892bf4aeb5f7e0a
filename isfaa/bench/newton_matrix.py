"""How good is the analytic Newton matrix of a white-dwarf step, and how hard is the solve?

For a relaxed white dwarf and a step dt = K dt_Courant of the implicit theta-method, the
Newton system is F(y) = 0 with the exact Jacobian J = dF/dy (probed by central finite
differences of the full residual, far-field tree gravity included) and the analytic,
first-ring matrix A that preconditions GMRES (``ImplicitTheta``: hydro terms, Omega
derivatives, near-field gravity).  Per K this measures

* the relative error |A v - J v| / |J v| for random velocities, the homologous radial
  velocity field v = r / R, random u and random rho perturbations (scaled unknowns);
* GMRES iterations on the FD operator J to true relative residuals 1e-1 and 1e-3 (right
  preconditioning, at most 200: :func:`right_preconditioned_gmres_history`),
  preconditioned by block-Jacobi, block symmetric Gauss-Seidel, PARDISO's factorisation
  of A and aggregation multigrid on A (``multigrid.py``): what one Newton
  iteration costs at that K;
* with ``--eigenvalues`` (dense, N <= ~1500): the eigenvalue of smallest modulus and the most
  negative real eigenvalue of J and of A.  A negative real eigenvalue of I - theta dt D
  means a linearly growing mode with theta dt sigma > 1: the step straddles an instability.

  isfaa bench newton_matrix                  # N = 1000, K = 10, 100
  isfaa bench newton_matrix --n 2000 --courant-multiples 10 50 --kernel wendland_c2 --eigenvalues
  isfaa bench newton_matrix --preconditioners sgs amg     # only these (bj, sgs, pardiso, amg)
  isfaa bench newton_matrix --far-field dense --omega-ring2
  isfaa bench newton_matrix --n 2000 --courant-multiples 100 300 1000 --deflation 16 2

With ``--far-field dense --omega-ring2 --line-profile`` the Newton direction d of the (nearly)
exact matrix (GMRES on J v to 1e-4, preconditioned by its dense LU) is followed from y0:
|F(y0 + lambda d)|_2 against the linear model |F + lambda J d|_2 for lambda = 1, 1/2, ...,
1/4096 (:func:`line_profile`), with the step's largest displacement a |dv| / h and density
change; ``newton_lambda_linear`` is the largest lambda where the two agree within 1 %.

With ``--deflation RADIAL DEGREE`` column ``gmres_adef1`` is GMRES preconditioned by the
two-level A-DEF1 of ``deflation.py`` over block SGS, its coarse space of RADIAL radial
B-splines x monomial fields of degree <= DEGREE (``deflation_columns`` columns, A Z by one
finite-difference J v each).

With ``--far-field dense`` the gravity Jacobian is ``near`` and the matrix gets, densely,
the point-mass tidal block of every pair outside the neighbour list (:func:`far_field_blocks`):
the errors are then those of that full matrix, and column ``gmres_lu`` is GMRES preconditioned
by its exact dense LU (the one-level preconditioners still work on the sparse near matrix).
``--omega-ring2`` adds, densely, what the first-ring pattern leaves out of the grad-h
terms (:func:`add_omega_second_ring`): a_i depends on Omega_j, and Omega_j on the positions
of all of j's neighbours k, not only on r_i and r_j.

Writes ``newton_matrix.csv`` to ``--out``, named ``newton_matrix_<kernel>.csv`` with ``--kernel``,
with ``_no-grad-h`` and ``_dense`` / ``_dense+omega-ring2`` appended for those switches.
"""
from __future__ import annotations

import csv

import numba as nb
import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from ..integrators import SimState
from ..integrators.state import NumericalInstability
from ..integrators.implicit.krylov import gmres_right
from ..integrators.implicit.newton import fd_matvec
from ..integrators.implicit.preconditioners import make_linear_solver
from ..integrators.implicit.residual import StepResidual, residual_scales
from ..neighbours.geometry import separation
from ..physics.eos.base import EOSRangeError
from ..run.runner import make_integrator, plan_run
from ..timing import Timers
from .common import add_out_argument, positive_float, positive_int
from .deflation import SPLINE_ORDER, adef1, coarse_space

COLUMNS = ("n", "kernel", "grad_h", "far_field", "K", "dt",
           "err_random_v", "err_radial_v", "err_random_u", "err_random_rho",
           "gmres_bj_1e-1", "gmres_bj_1e-3", "gmres_sgs_1e-1", "gmres_sgs_1e-3", "gmres_pardiso_1e-1", "gmres_pardiso_1e-3",
           "gmres_amg_1e-1", "gmres_amg_1e-3", "gmres_lu_1e-1", "gmres_lu_1e-3",
           "deflation_columns", "gmres_adef1_1e-1", "gmres_adef1_1e-3",
           "newton_step_max_disp_over_h", "newton_step_max_drho_over_rho", "newton_lambda_linear",
           "min_abs_eig_exact", "min_real_eig_exact", "min_abs_eig_analytic", "min_real_eig_analytic")
GMRES_RESTART = 200
PRECONDITIONERS = (("bj", "block-jacobi"), ("sgs", "block-sgs"), ("pardiso", "pardiso"), ("amg", "block-amg"))


def step_system(integ, state, dt):
    """The step's residual over a list frozen around y0 (``StepResidual``, what
    ``ImplicitTheta._attempt`` solves), F(y0), the analytic Newton matrix at y0, its
    pattern owner, y0 and the residual scales."""
    p0 = state.particles
    nl, jac = integ.frozen_list(p0.pos, p0.h)
    residual = StepResidual(integ, state, dt, nl)
    y0 = residual.y0.ravel()
    f = residual(y0)
    residual.assemble(jac)
    scale = residual_scales(p0, state.eos_state, state.rates, dt, residual.y0).ravel()
    return residual, f, jac.newton_matrix(residual.a), jac, y0, scale


def started_integrator(setup, values):
    """The run's implicit integrator, started on (a copy of) the scene's particles, with a
    viscosity switch initialised as a run does: (integrator, state)."""
    integ = make_integrator(setup, values)
    state = SimState(setup.particles.copy())
    integ.start(state)
    switch = setup.physics.viscosity_switch
    if switch is not None:
        switch.initialise(state.particles, state.rates)
    return integ, state


def far_field_blocks(pos, mass, g_const, offsets, indices) -> np.ndarray:
    """T_ij = d a_i / d x_j = G m_j (I / r^3 - 3 r r^T / r^5), r = x_i - x_j, for every pair
    outside the neighbour list (point masses: those pairs lie beyond the softening), else 0:
    an (n, n, 3, 3) array, O(N^2) memory."""
    n = len(pos)
    d = pos[:, None, :] - pos[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)
    np.fill_diagonal(r2, 1.0)
    far = ~np.eye(n, dtype=bool)
    for i in range(n):
        far[i, indices[offsets[i]:offsets[i + 1]]] = False
    inv3 = g_const * mass[None, :] / (r2 * np.sqrt(r2)) * far
    t = -3.0 * (inv3 / r2)[:, :, None, None] * d[:, :, :, None] * d[:, :, None, :]
    for a in range(3):
        t[:, :, a, a] += inv3
    return t


def with_dense_far_field(a, p, g_const, ctx, theta_dt) -> np.ndarray:
    """The Newton matrix A = I - theta dt D as a dense array plus the far pairs' gravity:
    d F_v,i / d v_j += -(theta dt)^2 T_ij, and on the own block +(theta dt)^2 sum_j T_ij."""
    n, nvar = p.n, p.dim + 2
    t = far_field_blocks(p.pos, p.mass, g_const, ctx.offsets, ctx.indices)
    dense = a.toarray()
    v = (np.arange(n)[:, None] * nvar + np.arange(3)[None, :]).ravel()
    dense[np.ix_(v, v)] -= theta_dt ** 2 * t.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)
    own = t.sum(axis=1)
    for i in range(n):
        dense[nvar * i:nvar * i + 3, nvar * i:nvar * i + 3] += theta_dt ** 2 * own[i]
    return dense


@nb.njit(cache=True)
def add_omega_second_ring(dense, pos, mass, rho, pressure, omega, grad_nbr, dom_dr, offsets, indices, periods,
                          theta_dt, nvar):
    """dense[v_i, v_k] += -theta dt R_ij,a dOmega_j/dr_k,b theta dt (and the opposite on v_j, as
    dOmega_j/dr_j = -sum_k dOmega_j/dr_k) for k in N(j), k != i: the second-ring part of the
    pressure force's dependence on Omega_j, R_ij = d a_i / d Omega_j = m_j A_j / Omega_j G_j r_ij
    (``pressure.pressure_omega_terms``, which holds the k = i share), dOmega_j/dr_k from
    ``pairs.omega_derivatives``."""
    n, dim = pos.shape
    dx = np.empty(dim)
    for i in range(n):
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            separation(pos, i, j, periods, dx)
            rij = mass[j] * pressure[j] / (omega[j] * rho[j] * rho[j]) / omega[j] * grad_nbr[e]
            for f in range(offsets[j], offsets[j + 1]):
                k = indices[f]
                if k == i:
                    continue
                for a in range(dim):
                    for b in range(dim):
                        t = -theta_dt * rij * dx[a] * dom_dr[f, b] * theta_dt
                        dense[nvar * i + a, nvar * k + b] += t
                        dense[nvar * i + a, nvar * j + b] -= t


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


def right_preconditioned_gmres_history(matvec, precond, rhs, tol, maxiter) -> np.ndarray:
    """Relative residuals |b - A x_k| / |b|, k = 1, 2, ..., of GMRES on A M^-1 u = b, x = M^-1 u
    until ``tol`` or ``maxiter`` (``krylov.gmres_right``; Newton-Krylov runs the same GMRES
    preconditioned on the left).
    With the preconditioner on the right the least-squares residual is the unpreconditioned
    one, so every preconditioner is counted against the same measure.  (SciPy's ``pr_norm``
    callback reports a preconditioned residual that at K = 1000 stood 100x above the true one:
    solves that had converged were counted as 'not within 200'.)"""
    return gmres_right(matvec, precond, rhs, tol, maxiter)[1]


def _gmres_iterations(matvec, rhs, precond) -> tuple[float, float]:
    """Iterations until the true relative residual falls below 1e-1 and 1e-3 (nan: not
    within GMRES_RESTART)."""
    h = right_preconditioned_gmres_history(matvec, precond.matvec, rhs, 1e-3, GMRES_RESTART)

    def first(t):
        return float(np.argmax(h < t) + 1) if np.any(h < t) else float("nan")
    return first(1e-1), first(1e-3)


LINE_PROFILE_STEPS = 13  # lambda = 1, 1/2, ..., 1/4096


def line_profile(residual, y, f, scale, d, jd) -> list[tuple[float, float, float]]:
    """(lambda, |F(y + lambda d)|_2 / |F(y)|_2, |F + lambda J d|_2 / |F(y)|_2) for lambda = 1,
    1/2, ..., 2^-(LINE_PROFILE_STEPS - 1), norms of F / scale (``jd`` = J d; NaN where the
    trial state is invalid): where the residual leaves its linear model along the Newton
    direction ``d``."""
    base = np.linalg.norm(f / scale)
    rows = []
    for j in range(LINE_PROFILE_STEPS):
        lam = 0.5 ** j
        try:
            actual = float(np.linalg.norm(residual(y + lam * d) / scale)) / base
        except (NumericalInstability, EOSRangeError, FloatingPointError):
            actual = float("nan")
        rows.append((lam, actual, float(np.linalg.norm((f + lam * jd) / scale)) / base))
    return rows


def largest_linear_lambda(rows, tol: float = 0.01) -> float:
    """The largest lambda of ``line_profile`` rows where the residual is within ``tol``
    (relative) of its linear model (0 where none is)."""
    for lam, actual, model in rows:
        if np.isfinite(actual) and abs(actual - model) <= tol * max(model, 1e-300):
            return lam
    return 0.0


def _newton_direction_row(residual, y, f, scale, lu, p, a, matvec) -> dict:
    """The exact-LU Newton direction's size and line profile (module docstring)."""
    z, _ = gmres_right(matvec, lambda r: sla.lu_solve(lu, r * scale, check_finite=False) / scale, -f / scale,
                       1e-4, GMRES_RESTART)
    d = z * scale
    du = d.reshape(p.n, -1)
    rows = line_profile(residual, y, f, scale, d, matvec(z) * scale)
    for lam, actual, model in rows:
        print(f"   lambda {lam:.3g}: |F(y0 + lambda d)| {actual:.4g}, linear model {model:.4g} (of |F(y0)|)")
    return {"newton_step_max_disp_over_h": float(np.max(a * np.linalg.norm(du[:, :p.dim], axis=1) / p.h)),
            "newton_step_max_drho_over_rho": float(np.max(np.abs(du[:, p.dim + 1]) / p.rho)),
            "newton_lambda_linear": largest_linear_lambda(rows)}


def _eigen(residual, a, y, scale) -> dict:
    size = y.size
    exact = np.empty((size, size))
    for k in range(size):
        e = np.zeros(size)
        e[k] = 1e-7 * scale[k]
        exact[:, k] = (residual(y + e) - residual(y - e)) / (2e-7 * scale[k])
    out = {}
    for name, m in (("exact", exact), ("analytic", a.toarray() if hasattr(a, "toarray") else a)):
        w = sla.eigvals(m * scale[None, :] / scale[:, None])
        out[f"min_abs_eig_{name}"] = float(np.min(np.abs(w)))
        out[f"min_real_eig_{name}"] = float(np.min(w.real[np.abs(w.imag) < 1e-9]))
    return out


def add_arguments(parser) -> None:
    parser.add_argument("--n", type=positive_int, default=1000,
                        help="particles of the relaxed white dwarf (default: %(default)s)")
    parser.add_argument("--courant-multiples", type=positive_float, nargs="+", default=[10.0, 100.0], metavar="K",
                        help="step dt = K dt_Courant, one row each (default: %(default)s)")
    parser.add_argument("--kernel", help="smoothing kernel of the star (default: the scene's)")
    parser.add_argument("--relax-tol", type=positive_float,
                        help="the model's relax_tol, E_kin / |E_grav| at which relaxing stops (default: the scene's)")
    parser.add_argument("--no-grad-h", dest="grad_h", action="store_false",
                        help="build and step the star without the grad-h terms (default: with them)")
    parser.add_argument("--far-field", choices=("sparse", "dense"), default="sparse",
                        help="sparse: the run's matrix (near-field gravity); dense (N <~ 3000): every pair "
                             "outside the neighbour list too, and GMRES on its exact LU (default: %(default)s)")
    parser.add_argument("--omega-ring2", action="store_true",
                        help="with --far-field dense: add the grad-h second ring to the dense matrix")
    parser.add_argument("--line-profile", action="store_true",
                        help="with --far-field dense --omega-ring2: follow the exact matrix's Newton direction and "
                             "print the residual against its linear model along it")
    parser.add_argument("--deflation", type=positive_int, nargs=2, metavar=("RADIAL", "DEGREE"),
                        help="also count GMRES with two-level A-DEF1 over block SGS on RADIAL radial B-splines x "
                             "monomial fields of degree <= DEGREE (<= 2) (default: off)")
    parser.add_argument("--eigenvalues", action="store_true",
                        help="smallest |eigenvalue| and most negative real eigenvalue of J and A (dense, N <~ 1500)")
    parser.add_argument("--preconditioners", nargs="+", choices=[label for label, _ in PRECONDITIONERS],
                        default=[label for label, _ in PRECONDITIONERS], metavar="P",
                        help="GMRES preconditioners to count iterations for: bj (block-Jacobi), sgs (block "
                             "SGS), pardiso (PARDISO), amg (block AMG) (default: all)")
    add_out_argument(parser, "the newton_matrix CSV table")


def run(args) -> None:
    if args.omega_ring2 and (args.far_field != "dense" or not args.grad_h):
        raise ValueError("--omega-ring2 needs --far-field dense and grad-h on (the term lives in a dense matrix)")
    if args.line_profile and not args.omega_ring2:
        raise ValueError("--line-profile needs --far-field dense --omega-ring2 (the Newton direction of the exact matrix)")
    if args.deflation and not (args.deflation[0] >= SPLINE_ORDER + 1 and args.deflation[1] <= 2):
        raise ValueError(f"--deflation RADIAL DEGREE: allowed RADIAL >= {SPLINE_ORDER + 1} (cubic splines) and "
                         f"DEGREE 1 or 2, got {args.deflation[0]} {args.deflation[1]}")
    bench_newton_matrix(args)


def bench_newton_matrix(args) -> None:
    """One row per K of ``args`` (the options of :func:`add_arguments`); the table to
    ``args.out``."""
    n, ks, far, ring2, eig, labels = (args.n, args.courant_multiples, args.far_field, args.omega_ring2,
                                      args.eigenvalues, args.preconditioners)
    sets = {"n": n, "integrator": "implicit", "solver": "newton-krylov", "grad_h": args.grad_h}
    if args.kernel:
        sets["kernel"] = args.kernel
    if args.relax_tol:
        sets["relax_tol"] = args.relax_tol
    if far == "dense":
        sets["gravity_jacobian"] = "near"
    far_label = far + ("+omega-ring2" if ring2 else "")
    rows = []
    for k in ks:
        job = plan_run("white_dwarf", [{**sets, "courant_multiple": k}], args.out / "newton_matrix_run", force=True)
        integ, state = started_integrator(job.scene.build(job.values), job.values)
        dt = k * integ.courant_dt(state)[0]
        residual, f, a, jac, y, scale = step_system(integ, state, dt)
        row = {"n": n, "kernel": job.values["kernel"], "grad_h": sets["grad_h"], "far_field": far_label,
               "K": k, "dt": dt}
        full = a
        if far == "dense":
            full = with_dense_far_field(a, state.particles, integ.physics.gravity.g_const, residual.ctx,
                                        residual.a)
            if ring2:
                c, q = residual.ctx, residual.ctx.particles
                add_omega_second_ring(full, q.pos, q.mass, q.rho, c.eos_state.pressure, c.omega, c.grad_nbr,
                                      c.omega_derivs[1], c.offsets, c.indices, np.asarray(c.periods, dtype=float),
                                      residual.a, q.dim + 2)
        row.update(_probe_errors(residual, full, y, scale, state.particles, np.random.default_rng(1)))
        matvec = fd_matvec(residual, y, f, scale)
        for label, kind in PRECONDITIONERS:
            if label not in labels:
                row[f"gmres_{label}_1e-1"] = row[f"gmres_{label}_1e-3"] = float("nan")
                continue
            solver = make_linear_solver(Timers(), kind, a.shape[0] // n)
            solver.factorize(a, jac)
            m = spla.LinearOperator(a.shape, matvec=lambda r, s=solver: s.solve(r * scale) / scale)
            row[f"gmres_{label}_1e-1"], row[f"gmres_{label}_1e-3"] = _gmres_iterations(matvec, -f / scale, m)
        row["deflation_columns"] = row["gmres_adef1_1e-1"] = row["gmres_adef1_1e-3"] = float("nan")
        if args.deflation:
            fine = make_linear_solver(Timers(), "block-sgs", a.shape[0] // n)
            fine.factorize(a, jac)
            z = coarse_space(state.particles.pos, state.particles.mass, *args.deflation, nvar=a.shape[0] // n)
            az = np.column_stack([matvec(z[:, j]) for j in range(z.shape[1])])
            m = spla.LinearOperator(a.shape, matvec=adef1(z, az, lambda r, s=fine: s.solve(r * scale) / scale))
            row["deflation_columns"] = z.shape[1]
            row["gmres_adef1_1e-1"], row["gmres_adef1_1e-3"] = _gmres_iterations(matvec, -f / scale, m)
        row["gmres_lu_1e-1"] = row["gmres_lu_1e-3"] = float("nan")
        if far == "dense":
            lu = sla.lu_factor(full, check_finite=False)
            m = spla.LinearOperator(a.shape, matvec=lambda r: sla.lu_solve(lu, r * scale, check_finite=False) / scale)
            row["gmres_lu_1e-1"], row["gmres_lu_1e-3"] = _gmres_iterations(matvec, -f / scale, m)
            if args.line_profile:
                row.update(_newton_direction_row(residual, y, f, scale, lu, state.particles, residual.a, matvec))
        if eig:
            row.update(_eigen(residual, full, y, scale))
        rows.append(row)
        print(f"newton matrix n={n} {row['kernel']} K={k:g} (dt {dt:.3g} s): |A v - J v|/|J v| random v "
              f"{row['err_random_v']:.2e}, radial v {row['err_radial_v']:.2e}, random u {row['err_random_u']:.1e}, "
              f"random rho {row['err_random_rho']:.1e}; GMRES to 1e-1/1e-3: block-Jacobi "
              f"{row['gmres_bj_1e-1']:g}/{row['gmres_bj_1e-3']:g}, block SGS {row['gmres_sgs_1e-1']:g}/"
              f"{row['gmres_sgs_1e-3']:g}, PARDISO {row['gmres_pardiso_1e-1']:g}/"
              f"{row['gmres_pardiso_1e-3']:g}, block AMG {row['gmres_amg_1e-1']:g}/{row['gmres_amg_1e-3']:g}, "
              f"dense LU {row['gmres_lu_1e-1']:g}/{row['gmres_lu_1e-3']:g}, "
              f"A-DEF1 ({row['deflation_columns']:g} columns) {row['gmres_adef1_1e-1']:g}/{row['gmres_adef1_1e-3']:g} "
              f"(nan: not within {GMRES_RESTART} or not run)"
              + (f"; min |eig| exact {row['min_abs_eig_exact']:.3g} (min real {row['min_real_eig_exact']:.3g}), "
                 f"analytic {row['min_abs_eig_analytic']:.3g} (min real {row['min_real_eig_analytic']:.3g})"
                 if eig else ""), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    suffix = (f"_{args.kernel}" if args.kernel else "") + ("" if sets["grad_h"] else "_no-grad-h") \
        + ("" if far == "sparse" else f"_{far_label}") \
        + (f"_deflation{args.deflation[0]}x{args.deflation[1]}" if args.deflation else "")
    with open(args.out / f"newton_matrix{suffix}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
