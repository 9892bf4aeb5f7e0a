"""Analytic Jacobian of the SPH rates (isfaa.physics.jacobian and every term's
``add_jacobian``) against central finite differences of the rates themselves.

Unknowns per particle are y = [v_0 .. v_{d-1}, u, rho]; positions follow r = r0 + dxdv * v
within a step, and h = eta (m/rho)^(1/d), so the FD perturbs exactly what the implicit
step perturbs: v_k moves r_k by dxdv * dv, rho_k moves h_k.  With grad_h=False (Omega = 1)
the analytic blocks are the exact derivative, so every column must match the FD column.
"""
import sys

import numba
import numpy as np
import pytest
import scipy.sparse as sp

from isfaa.kernels import get_kernel
from isfaa.neighbours import build_neighbour_list
from isfaa.particles.particle_set import ParticleSet
from isfaa.physics.assembly import Physics
from isfaa.physics.density import consistent_density
from isfaa.physics.eos import IdealGas
from isfaa.physics.gravity import DirectGravity, softening_table
from isfaa.physics.gravity.softening_terms import _dpsi_deps_derivatives
from isfaa.physics.jacobian import BlockJacobian
from isfaa.physics.pairs import gradient_factors
from isfaa.physics.terms import ArtificialViscosity, Continuity, PressureForce
from isfaa.physics.terms.conduction import HeatConduction, PowerLawConductivity
from isfaa.units import K_BOLTZMANN
from isfaa.timing import Timers

ETA = 1.3
DXDV = 0.02             # theta dt of a typical step: makes the position chain rule matter
N_OF_DIM = {1: 12, 2: 36, 3: 64}
# Finite-difference steps, chosen by scanning 1e-6..1e-3 (truncation error falls with the
# step, round-off ~eps |f| / (step |column|) grows).  Velocity: central second-order
# difference with a small step, because the viscosity has a kink at v_ij.r_ij = 0 and the
# position moves with it; u and rho: fourth-order central difference (stencil +-1, +-2
# steps), because in 1D the continuity rho column is truncation-limited (3.6e-7 at step
# 1e-4 with second order) while the viscosity u and rho columns are round-off-limited (they
# are small against |f|), so no single second-order step is comfortably below 1e-6.  Kinks
# of the kernel crossed by the stencil are excluded column by column (_smooth_columns).
# Worst column errors measured with these steps: 7.8e-8 (1D viscosity, a velocity column,
# round-off), <= 3e-9 in every other case, against the 1e-6 criterion.
STEP_V = 1e-6           # absolute (velocities are O(0.3)); 1e-4 straddles a kink in 3D (error 8e-2)
STEP_U = 1e-3           # relative to u_k
STEP_RHO = 1e-4         # relative to rho_k
COLUMN_RTOL = 1e-6      # the criterion: column by column, relative 1e-6 in the 2-norm


def _particles(dim, periodic, seed=0, n=None):
    """Perturbed lattice in [-1/2, 1/2]^d with (rho, h) consistent, random v and u."""
    rng = np.random.default_rng(seed)
    n = N_OF_DIM[dim] if n is None else n
    side = int(round(n ** (1 / dim)))
    g = (np.arange(side) + 0.5) / side - 0.5
    pos = np.stack([x.ravel() for x in np.meshgrid(*[g] * dim, indexing="ij")], 1)
    pos += 0.15 / side * rng.standard_normal(pos.shape)
    n = len(pos)
    mass = np.full(n, 1.0 / n) * (1 + 0.2 * rng.random(n))
    periods = np.ones(dim) if periodic else np.zeros(dim)
    if periodic:
        pos = np.mod(pos + 0.5, 1) - 0.5
    k = get_kernel("cubic_spline", dim)
    rho, h = consistent_density(pos, mass, np.full(n, ETA / side), k, ETA, periods, np.full(dim, -0.5))
    vel = 0.3 * rng.standard_normal((n, dim))  # random: about half the pairs approach (viscosity on)
    u = 1 + 0.3 * rng.random(n)
    return ParticleSet(pos, vel, mass, u, rho, h), periods, k


def _rates_vec(phys, p, nl):
    r, _ = phys.rates(p, nl, Timers())
    return np.column_stack([r.acc, r.du, r.drho]).ravel()


def _perturbed(p, k, c, mult, dxdv):
    """Copy of p with unknown c of particle k moved by mult steps; returns (copy, step)."""
    q = p.copy()
    dim = p.dim
    if c < dim:
        d = STEP_V
        q.vel[k, c] += mult * d
        q.pos[k, c] += mult * d * dxdv
    elif c == dim:
        d = STEP_U * q.u[k]
        q.u[k] += mult * d
    else:
        d = STEP_RHO * q.rho[k]
        q.rho[k] += mult * d
        q.h[k] = ETA * (q.mass[k] / q.rho[k]) ** (1 / dim)
    return q, d


def _fd_jacobian(phys, p, nl, dxdv):
    """Finite differences of the rates, one column per unknown (see the steps above).  The
    many tiny evaluations run on one numba thread: waking the pool costs more than the work
    (0.14 ms vs 15 ms per 2D evaluation on a loaded 2-core machine).  The analytic Jacobian
    runs on all threads."""
    nvar = p.dim + 2
    cols = []
    threads = numba.get_num_threads()
    numba.set_num_threads(1)

    def diff(k, c, mult):
        (qp, d), (qm, _) = _perturbed(p, k, c, mult, dxdv), _perturbed(p, k, c, -mult, dxdv)
        return _rates_vec(phys, qp, nl) - _rates_vec(phys, qm, nl), d

    try:
        for k in range(p.n):
            for c in range(nvar):
                d1, d = diff(k, c, 1)
                if c < p.dim:
                    cols.append(d1 / (2 * d))
                else:
                    d2, _ = diff(k, c, 2)
                    cols.append((8 * d1 - d2) / (12 * d))
    finally:
        numba.set_num_threads(threads)
    return np.column_stack(cols)


def _analytic(phys, p, nl, dxdv):
    jac = BlockJacobian.from_pairs(nl.offsets, nl.indices, p.dim + 2)
    _, ctx = phys.evaluate(p, nl, Timers())
    phys.add_jacobian(ctx, jac, dxdv, Timers())
    return jac


def _column_errors(a, b):
    """Relative 2-norm error per column (absolute where the FD column is exactly zero)."""
    num = np.linalg.norm(a - b, axis=0)
    den = np.linalg.norm(b, axis=0)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), num)


def _min_image(dx, periods):
    return dx - periods * np.round(dx / np.where(periods > 0, periods, 1.0))


KERNEL_KINKS = np.array([1.0, 2.0])  # cubic spline: f''' jumps at q = 1 and 2 (G = f'/q is only C^1)


def _smooth_columns(p, nl, periods, dxdv, viscosity):
    """Mask of the columns whose FD stencil crosses no kink of the rates.

    The Jacobian only needs first derivatives, which are continuous, but a central
    difference across a jump of the second derivative is only first-order accurate
    (error ~ step * jump), so such a column says nothing about the Jacobian at 1e-6.
    Kinks: the viscosity switches off at w = v_ij . r_ij = 0; the kernel gradient's second
    derivative jumps at q = r/h in KERNEL_KINKS.  A velocity step moves r_k by dxdv * STEP_V;
    a rho step changes h_k by STEP_RHO / d relative (twice that at the outer points of
    its fourth-order stencil).  Some margin is kept."""
    dim, nvar = p.dim, p.dim + 2
    ok = np.ones(p.n * nvar, bool)
    for i in range(p.n):
        for j in nl.indices[nl.offsets[i]:nl.offsets[i + 1]]:
            dx = _min_image(p.pos[i] - p.pos[j], periods)
            dv = p.vel[i] - p.vel[j]
            r = np.linalg.norm(dx)
            dw = STEP_V * np.abs(dx + dxdv * dv)   # change of w per velocity component
            dr = STEP_V * dxdv * np.abs(dx) / r    # change of r per velocity component
            near = np.zeros(dim, bool)
            if viscosity:
                near |= abs(dv @ dx) <= 2 * dw
            for hk in (p.h[i], p.h[j]):
                near |= np.min(np.abs(r / hk - KERNEL_KINKS)) <= 2 * dr / hk
            for k in (i, j):
                ok[k * nvar:k * nvar + dim] &= ~near
            q = r / p.h[i]  # rho_i moves h_i, so q_ij = r / h_i, by up to 2 q STEP_RHO / d
            if np.min(np.abs(q - KERNEL_KINKS)) <= 3 * q * STEP_RHO / dim:
                ok[i * nvar + dim + 1] = False
    return ok


TERMS = {"continuity": Continuity, "pressure": PressureForce,
         "viscosity": lambda: ArtificialViscosity(1.0, 2.0, 0.01)}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("names", [("continuity",), ("pressure",), ("viscosity",),
                                   ("continuity", "pressure", "viscosity")],
                         ids=["continuity", "pressure", "viscosity", "all"])
def test_pair_term_jacobian_matches_finite_differences(dim, names):
    p, periods, k = _particles(dim, periodic=True)
    phys = Physics(k, periods, IdealGas(5 / 3), tuple(TERMS[t]() for t in names), None, grad_h=False)
    nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
    smooth = _smooth_columns(p, nl, periods, DXDV, "viscosity" in names)
    # columns skipped for a kink inside their stencil: measured 0 (1D, 3D) and 2 of 144 (2D)
    assert np.count_nonzero(~smooth) <= 0.02 * smooth.size
    d_an = _analytic(phys, p, nl, DXDV).rate_matrix().toarray()
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    # the matrix is not trivially zero: every particle has coupled neighbours
    assert np.count_nonzero(np.linalg.norm(d_fd, axis=0)) >= p.n
    err = np.where(smooth, _column_errors(d_an, d_fd), 0.0)
    worst = int(np.argmax(err))
    assert err.max() < COLUMN_RTOL, (f"column {worst} (particle {worst // (dim + 2)}, unknown "
                                     f"{worst % (dim + 2)}): relative error {err.max():.2e}")


# mu with T = (gamma - 1) mu m_p u / k = u, so that the temperatures are O(1) as the u are
MU_T_IS_U = K_BOLTZMANN / ((5 / 3 - 1) * 1.67262192e-24)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("names", [("continuity", "conduction"), ("continuity", "pressure", "viscosity", "conduction")],
                         ids=["conduction", "all"])
def test_heat_conduction_jacobian_matches_finite_differences(dim, names):
    """Heat conduction's blocks (T through u and rho, kappa(rho, T), 1/(rho_i rho_j), r_ij
    through the positions, h through rho) with a power-law conductivity kappa ~ rho^-1 T^(5/2),
    so that every column of the term is exercised; continuity on, so h follows rho."""
    p, periods, k = _particles(dim, periodic=True)
    cond = HeatConduction(PowerLawConductivity(0.2, rho_exponent=-1.0, temperature_exponent=2.5))
    terms = tuple(cond if t == "conduction" else TERMS[t]() for t in names)
    phys = Physics(k, periods, IdealGas(5 / 3, MU_T_IS_U), terms, None, grad_h=False)
    nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
    smooth = _smooth_columns(p, nl, periods, DXDV, "viscosity" in names)
    assert np.count_nonzero(~smooth) <= 0.02 * smooth.size
    d_an = _analytic(phys, p, nl, DXDV).rate_matrix().toarray()
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    u_rows = np.arange(p.n) * (dim + 2) + dim
    # conduction's share of the u rows is not negligible against the rest (teeth)
    alone = Physics(k, periods, IdealGas(5 / 3, MU_T_IS_U), (cond,), None, grad_h=False)
    assert np.linalg.norm(_rates_vec(alone, p, nl)) > 0.1 * np.linalg.norm(_rates_vec(phys, p, nl)[u_rows])
    err = np.where(smooth, _column_errors(d_an, d_fd), 0.0)
    worst = int(np.argmax(err))
    assert err.max() < COLUMN_RTOL, (f"column {worst} (particle {worst // (dim + 2)}, unknown "
                                     f"{worst % (dim + 2)}): relative error {err.max():.2e}")


@pytest.mark.parametrize("dim", [2, 3])
def test_heat_conduction_jacobian_with_the_stellar_eos(dim, monkeypatch):
    """The same check in white-dwarf-like matter: C/O at rho ~ 1e6 g/cc (the masses scaled),
    T = 1e8-1.3e8 K (partially degenerate electrons: T from the stellar EOS's inversion of
    u, dT/du and dT/drho from its interpolant), kappa ~ T^3 / rho; continuity on.  Here
    d ln T / d ln u = 13-20, so the u step is 1e-5 of u (T moves 2e-4): at the module's 1e-3
    (T moves 2 %, across the EOS table's cells, where the interpolant is only C^2) the
    worst u column differed by 3.2e-6 / 2.8e-6 (2D / 3D).  Measured with 1e-5: u columns
    5.1e-10 / 5.9e-10, rho 5.4e-10 / 1.3e-9, velocity 9.1e-9 / 2.7e-8."""
    from isfaa.physics.eos import StellarEOS, composition_from_spec

    monkeypatch.setattr(sys.modules[__name__], "STEP_U", 1e-5)

    p, periods, k = _particles(dim, periodic=True)
    eos = StellarEOS(composition_from_spec("C12:0.5,O16:0.5"))
    p.mass *= 1e6
    p.rho *= 1e6
    rng = np.random.default_rng(5)
    p.u = eos.thermo(p.rho, 1e8 * (1.0 + 0.3 * rng.random(p.n))).energy
    cond = HeatConduction(PowerLawConductivity(1e10, rho_exponent=-1.0, temperature_exponent=3.0,
                                               rho_ref=1e6, t_ref=1e8))
    phys = Physics(k, periods, eos, (Continuity(), cond), None, grad_h=False)
    nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
    smooth = _smooth_columns(p, nl, periods, DXDV, False)
    d_an = _analytic(phys, p, nl, DXDV).rate_matrix().toarray()
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    err = np.where(smooth, _column_errors(d_an, d_fd), 0.0)
    worst = int(np.argmax(err))
    assert err.max() < COLUMN_RTOL, (f"column {worst} (particle {worst // (dim + 2)}, unknown "
                                     f"{worst % (dim + 2)}): relative error {err.max():.2e}")


def test_heat_conduction_grad_h_jacobian_is_exact_but_for_the_second_ring():
    """grad_h=True: conduction's Gbar_ij carries G_i / Omega_i and G_j / Omega_j.  Its blocks
    hold d/dOmega_i through ``add_omega_chain_rule`` and Omega_j through rho_j and the pair's
    own positions; Omega_j's dependence on j's other neighbours lies outside the pattern (as
    for the pressure force).  So the u and rho columns are exact, the velocity columns not.
    Measured (relative 2-norm, theta dt = 0.02, 2D / 3D): u columns 3.7e-12 / 3.6e-12, rho
    columns 4.2e-8 / 1.8e-11, worst velocity column 0.023 / 0.0047; with conduction's Omega
    blocks left out (a probe outside the test) rho 0.15 / 0.091 and velocity 0.047 / 0.016."""
    for dim in (2, 3):
        p, periods, k = _particles(dim, periodic=True)
        nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
        nvar = dim + 2
        kind = np.arange(p.n * nvar) % nvar
        cond = HeatConduction(PowerLawConductivity(0.2, rho_exponent=-1.0, temperature_exponent=2.5))
        phys = Physics(k, periods, IdealGas(5 / 3, MU_T_IS_U), (Continuity(), cond), None, grad_h=True)
        err = _column_errors(_analytic(phys, p, nl, DXDV).rate_matrix().toarray(), _fd_jacobian(phys, p, nl, DXDV))
        assert err[kind >= dim].max() < COLUMN_RTOL, f"{dim}D worst u/rho column {err[kind >= dim].max():.2e}"
        assert err[kind < dim].max() < 0.05, f"{dim}D worst velocity column {err[kind < dim].max():.3f}"


def test_finite_difference_check_sees_the_position_chain_rule():
    """The check has teeth: dropping the d f/d r * dxdv part (dxdv = 0 in the analytic
    blocks while the FD moves r by dxdv * dv) fails it by orders of magnitude."""
    p, periods, k = _particles(2, periodic=True)
    phys = Physics(k, periods, IdealGas(5 / 3), tuple(f() for f in TERMS.values()), None, grad_h=False)
    nl = build_neighbour_list(p.pos, p.h, periods, np.full(2, -0.5), skin=0.3, sort_rows=True)
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    wrong = _analytic(phys, p, nl, 0.0).rate_matrix().toarray()
    assert _column_errors(wrong, d_fd)[np.arange(d_fd.shape[1]) % 4 < 2].max() > 1e3 * COLUMN_RTOL


def _all_pairs_list(p, periods, dim):
    # h = 10 >> box: every pair is within the (huge) search radius, so the near-field
    # Jacobian covers every pair the direct sum couples
    return build_neighbour_list(p.pos, np.full(p.n, 10.0), periods, np.full(dim, -0.5), skin=0.0,
                                sort_rows=True)


@pytest.mark.parametrize("dim", [2, 3])
def test_gravity_jacobian_with_all_pairs_matches_finite_differences(dim):
    p, periods, k = _particles(dim, periodic=False)
    phys = Physics(k, periods, None, (), DirectGravity(k, 1.0, 0.05), grad_h=False)
    nl = _all_pairs_list(p, periods, dim)
    assert nl.n_pairs == p.n * (p.n - 1)
    jac = _analytic(phys, p, nl, DXDV)
    d_an = jac.rate_matrix().toarray()
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    # With fixed softening gravity depends on positions only: u and rho columns vanish.
    nvar = dim + 2
    vel_cols = np.array([c % nvar < dim for c in range(p.n * nvar)])
    assert np.all(d_fd[:, ~vel_cols] == 0.0) and np.all(d_an[:, ~vel_cols] == 0.0)
    # 1e-6: the force factor is a linear interpolant on a 4097-node table and the Jacobian
    # uses its exact piecewise slope, so analytic == FD up to FD truncation/round-off (measured ~3e-8)
    err = _column_errors(d_an[:, vel_cols], d_fd[:, vel_cols])
    assert err.max() < COLUMN_RTOL


@pytest.mark.parametrize("dim", [2, 3])
def test_adaptive_softening_gravity_jacobian_has_its_density_columns(dim, monkeypatch):
    # Softening e_i = h_i = eta (m/rho_i)^(1/d) (the white-dwarf default): the softened force
    # of every pair inside q_max e_ij depends on rho_i and rho_j.  Continuity is on so that h
    # follows rho, as in the implicit step; grad_h=False makes the continuity blocks exact, so
    # every column must match, the rho columns included (measured max error 5e-8 in 2D, 6.3e-8
    # in 3D; without them the rho columns are missing outright, error 1).
    # Before those columns existed the white dwarf's random-rho J.v was off by 4.4e-3 with
    # grad-h off (2.5e-2 of the off-identity part), now 4e-8.
    # rho step 1e-7 instead of 1e-4: the force factor is linear between table nodes 5e-4
    # apart in q, and a relative step of 1e-4 in e moves q across nodes in most pairs, where
    # the FD blends two slopes (measured column error 2e-4 from that alone).
    # The softening's grad-h force is off here (its own blocks: the next test).
    monkeypatch.setattr(sys.modules[__name__], "STEP_RHO", 1e-7)
    p, periods, k = _particles(dim, periodic=False)
    phys = Physics(k, periods, None, (Continuity(),), DirectGravity(k, 1.0, None, grad_h_terms=False), grad_h=False)
    nl = _all_pairs_list(p, periods, dim)
    d_an = _analytic(phys, p, nl, DXDV).rate_matrix().toarray()
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    nvar = dim + 2
    rho_cols = np.array([c % nvar == dim + 1 for c in range(p.n * nvar)])
    vel_rows = np.array([c % nvar < dim for c in range(p.n * nvar)])
    assert np.linalg.norm(d_fd[np.ix_(vel_rows, rho_cols)]) > 0  # the softening does couple them
    err = _column_errors(d_an, d_fd)
    assert err.max() < COLUMN_RTOL, (err[rho_cols].max(), err[~rho_cols].max())


def _softening_second_ring(p, nl, k, dxdv):
    """What the Newton matrix leaves out of the softening's grad-h force (its blocks stop at
    the first ring, ``softening_terms.softening_z_jacobian``): in a_i's neighbour-side term
    R_ij Z_j, R_ij = -m_j G_j r_ij c_j, c_j = -h_j/(2 d rho_j) (Omega = 1), the dependence of
    Z_j = sum_l m_l D(r_jl, eps_jl) on x_l and rho_l of j's other neighbours l, with x_j's
    share of those pairs.  Written out pair by pair, independently of the numba loops."""
    n, dim = p.pos.shape
    nvar, tab = dim + 2, softening_table(k)
    _, grad_nbr, _ = gradient_factors(p.pos, p.mass, p.rho, p.h, nl.offsets, nl.indices, np.zeros(dim),
                                      k.kind, k.sigma, False)
    c, dh = -p.h / (2 * dim * p.rho), -p.h / (dim * p.rho)
    out = np.zeros((n * nvar, n * nvar))
    for i in range(n):
        rows = slice(i * nvar, i * nvar + dim)
        for e in range(nl.offsets[i], nl.offsets[i + 1]):
            j = nl.indices[e]
            r_ij = -p.mass[j] * grad_nbr[e] * (p.pos[i] - p.pos[j]) * c[j]
            for m in set(range(n)) - {i, j}:
                dx = p.pos[j] - p.pos[m]
                r, ep = np.linalg.norm(dx), 0.5 * (p.h[j] + p.h[m])
                if r >= tab.q_max * ep:
                    continue
                d_r, d_e = _dpsi_deps_derivatives(r, ep, dim, tab.potential_eps_derivative,
                                                  tab.potential_eps_derivative_slope, tab.q_max)
                dz_dxm = -p.mass[m] * d_r * dx / r  # d Z_j / d x_m; x_j gets minus it
                out[rows, m * nvar:m * nvar + dim] += np.outer(r_ij, dz_dxm) * dxdv
                out[rows, j * nvar:j * nvar + dim] -= np.outer(r_ij, dz_dxm) * dxdv
                out[rows, m * nvar + dim + 1] += r_ij * p.mass[m] * 0.5 * d_e * dh[m]
    return out


@pytest.mark.parametrize("dim", [2, 3])
def test_softening_grad_h_force_jacobian_is_exact_up_to_its_second_ring(dim, monkeypatch):
    # The grad-h force of adaptive softening (gravity/softening_terms.py): its blocks at
    # fixed Z (the pressure loops) plus Z's dependence on positions and rho in the first
    # ring, with grad_h=False (Omega = 1).  Adding the second ring written out independently
    # (above) must give the FD matrix column by column (measured max error 1.1e-7 in 2D,
    # 1.4e-7 in 3D); without it the matrix is off by 6.3e-3 / 5.2e-3 (the second ring's
    # share on this unrelaxed set), and without the force's blocks at all by 7.5e-2 / 0.149.
    monkeypatch.setattr(sys.modules[__name__], "STEP_RHO", 1e-7)  # as in the test above
    p, periods, k = _particles(dim, periodic=False)
    nl = _all_pairs_list(p, periods, dim)
    phys = Physics(k, periods, None, (Continuity(),), DirectGravity(k, 1.0, None), grad_h=False)
    d_fd = _fd_jacobian(phys, p, nl, DXDV)
    d_an = _analytic(phys, p, nl, DXDV).rate_matrix().toarray()
    err = _column_errors(d_an + _softening_second_ring(p, nl, k, DXDV), d_fd)
    assert err.max() < COLUMN_RTOL, err.max()
    first_ring_only = np.linalg.norm(d_an - d_fd) / np.linalg.norm(d_fd)
    assert 1e-3 < first_ring_only < 2e-2  # the second ring is real, and small


def _reference_dense(jac, offsets, indices, nvar):
    """D assembled independently from the blocks: block row i holds the columns
    {i} u neighbours(i) in increasing order, one slot each."""
    n = offsets.size - 1
    d = np.zeros((n * nvar, n * nvar))
    for i in range(n):
        cols = sorted(set(indices[offsets[i]:offsets[i + 1]].tolist()) | {i})
        assert len(cols) == jac.slot_start[i + 1] - jac.slot_start[i]
        for s, j in enumerate(cols):
            d[i * nvar:(i + 1) * nvar, j * nvar:(j + 1) * nvar] = jac.blocks[jac.slot_start[i] + s]
    return d


@pytest.mark.parametrize("dim", [2, 3])
def test_newton_matrix_is_identity_minus_factor_times_rate_matrix(dim):
    p, periods, k = _particles(dim, periodic=True, seed=3)
    phys = Physics(k, periods, IdealGas(5 / 3), tuple(f() for f in TERMS.values()), None, grad_h=False)
    nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
    jac = _analytic(phys, p, nl, DXDV)
    nvar = dim + 2
    ref = _reference_dense(jac, nl.offsets, nl.indices, nvar)
    assert np.abs(ref).max() > 0
    # rate_matrix is computed as (I + D) - I: exact off the diagonal, round-off (~eps * 1)
    # on diagonal entries
    np.testing.assert_allclose(jac.rate_matrix().toarray(), ref, rtol=0, atol=4 * np.finfo(float).eps)
    eye = np.eye(ref.shape[0])
    for f in (0.0, 0.37, 2.5e-3):
        m = jac.newton_matrix(f)
        assert isinstance(m, sp.csr_matrix) and m.shape == ref.shape
        # same IEEE operations (1 - f*b): equal to a few ulps of the largest entry
        np.testing.assert_allclose(m.toarray(), eye - f * ref, rtol=0,
                                   atol=4 * np.finfo(float).eps * max(1.0, f * np.abs(ref).max()))


@pytest.mark.parametrize("dim, periodic", [(1, True), (2, True), (3, True), (2, False)])
def test_pattern_sorted_with_diagonal_and_expected_nnz(dim, periodic):
    p, periods, _ = _particles(dim, periodic, seed=1, n={1: 40, 2: 100, 3: 125}[dim])
    nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.1, sort_rows=True)
    nvar = dim + 2
    jac = BlockJacobian.from_pairs(nl.offsets, nl.indices, nvar)
    n, pairs = p.n, nl.n_pairs
    assert pairs > 0
    assert jac.cols.size == (pairs + n) * nvar**2
    assert jac.shape == (n * nvar, n * nvar)
    assert jac.blocks.shape == (pairs + n, nvar, nvar)
    m = jac.newton_matrix(0.1)
    assert m.nnz == (pairs + n) * nvar**2
    assert m.has_sorted_indices
    indptr, cols = jac.indptr, jac.cols
    for i in range(n):
        expect_blocks = sorted(set(nl.indices[nl.offsets[i]:nl.offsets[i + 1]].tolist()) | {i})
        for a in range(nvar):
            row = cols[indptr[i * nvar + a]:indptr[i * nvar + a + 1]]
            assert np.all(np.diff(row) > 0)                        # strictly sorted
            assert i * nvar + a in row                             # diagonal entry present
            block_cols = row[::nvar] // nvar
            assert block_cols.tolist() == expect_blocks            # one block per neighbour, sorted
            assert np.array_equal(row, (block_cols[:, None] * nvar + np.arange(nvar)).ravel())
        # the diagonal slot is the block of column i, every pair slot that of its j
        assert expect_blocks[jac.diag_slot[i] - jac.slot_start[i]] == i
        for e in range(nl.offsets[i], nl.offsets[i + 1]):
            assert expect_blocks[jac.pair_slot[e] - jac.slot_start[i]] == nl.indices[e]


def test_pattern_of_a_hand_made_list_with_empty_and_trailing_diagonal_rows():
    # row 0: neighbours after i; row 1 and 3: all before i (diagonal block last); row 2: none
    offsets = np.array([0, 2, 3, 3, 4], np.int64)
    indices = np.array([1, 3, 0, 0], np.int32)
    jac = BlockJacobian.from_pairs(offsets, indices, 2)
    assert jac.slot_start.tolist() == [0, 3, 5, 6, 8]
    assert jac.diag_slot.tolist() == [0, 4, 5, 7]
    assert jac.pair_slot.tolist() == [1, 2, 3, 6]
    expect_rows = [[0, 1, 2, 3, 6, 7], [0, 1, 2, 3, 6, 7], [0, 1, 2, 3], [0, 1, 2, 3],
                   [4, 5], [4, 5], [0, 1, 6, 7], [0, 1, 6, 7]]
    rows = [jac.cols[jac.indptr[r]:jac.indptr[r + 1]].tolist() for r in range(8)]
    assert rows == expect_rows
    # with no blocks filled the Newton matrix is exactly the identity
    assert np.array_equal(jac.newton_matrix(0.5).toarray(), np.eye(8))


def test_grad_h_jacobian_has_the_omega_derivatives_of_the_first_ring():
    """grad_h=True: Omega_i depends on rho_i (through h_i) and on the positions of i and its
    neighbours; the blocks carry all of that (``pairs.omega_derivatives``), and for a_i's
    dependence on a neighbour's Omega_j its rho_j part and the pair's own share of the
    positions.  Left out: Omega_j's dependence on j's other neighbours (the second ring,
    outside the first-ring pattern).  So continuity is exact, every u and rho column is
    exact, and only the velocity columns of the pressure force keep an error.
    Measured (relative 2-norm, theta dt = 0.02; before these derivatives in brackets):
    continuity alone worst column 3e-10 / 8e-10 (0.45 / 1.4); all terms: rho columns 7e-8 /
    3e-11 (0.25 / 0.34), worst velocity column 0.060 / 0.019, whole D 0.010 / 0.0054
    (0.018 / 0.020); contraction factor ||I - J_an^-1 J_exact||_2 of Newton 0.0071 / 0.0028
    (0.013 / 0.0094).  The contraction still grows with theta dt (3D: 9.6 at 0.2, 78 at 1.0,
    against 7.0 and 1900 before), so only the small-step value is asserted."""
    for dim in (2, 3):
        p, periods, k = _particles(dim, periodic=True)
        nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
        nvar = dim + 2
        kind = np.arange(p.n * nvar) % nvar
        cont = Physics(k, periods, IdealGas(5 / 3), (Continuity(),), None, grad_h=True)
        err = _column_errors(_analytic(cont, p, nl, DXDV).rate_matrix().toarray(), _fd_jacobian(cont, p, nl, DXDV))
        assert err.max() < COLUMN_RTOL, f"{dim}D continuity worst column {err.max():.2e}"
        phys = Physics(k, periods, IdealGas(5 / 3), tuple(f() for f in TERMS.values()), None, grad_h=True)
        d_an = _analytic(phys, p, nl, DXDV).rate_matrix().toarray()
        d_fd = _fd_jacobian(phys, p, nl, DXDV)
        err = _column_errors(d_an, d_fd)
        assert err[kind >= dim].max() < COLUMN_RTOL, f"{dim}D worst u/rho column {err[kind >= dim].max():.2e}"
        assert err[kind < dim].max() < 0.1, f"{dim}D worst velocity column {err[kind < dim].max():.3f}"
        assert np.linalg.norm(d_an - d_fd) / np.linalg.norm(d_fd) < 0.015
        # contraction factor of Newton with this matrix near the solution: ||I - J_an^-1 J_fd||_2
        eye = np.eye(d_fd.shape[0])
        j_an, j_fd = eye - DXDV * d_an, eye - DXDV * d_fd
        contraction = np.linalg.norm(eye - np.linalg.solve(j_an, j_fd), 2)
        assert contraction < 0.01, f"{dim}D contraction {contraction:.3g}"


def _ring_pairs(n, reach):
    """Symmetric, row-sorted pairs of n points on a ring, each joined to ``reach`` per side."""
    rows = [sorted({(i + d) % n for d in range(-reach, reach + 1)} - {i}) for i in range(n)]
    offsets = np.zeros(n + 1, np.int64)
    offsets[1:] = np.cumsum([len(r) for r in rows])
    return offsets, np.concatenate(rows).astype(np.int64)


def test_newton_block_rows_hold_the_csr_newton_matrix():
    # the block preconditioners read I - factor D as block rows, not as CSR: the same matrix
    from isfaa.integrators.implicit.linear import _csr_to_blocks

    jac = BlockJacobian.from_pairs(*_ring_pairs(12, 2), 5)
    jac.blocks[:] = np.random.default_rng(0).normal(size=jac.blocks.shape)
    system = jac.newton_system(0.3)
    rows, ref = system.block_rows(), _csr_to_blocks(system.csr().indptr, system.csr().indices,
                                                    system.csr().data, 5)
    for got, want in zip(rows, ref):
        np.testing.assert_array_equal(got, want)
    assert system.block_rows() is rows  # built once


def test_a_rebuilt_pattern_recycles_the_old_block_storage():
    # an implicit step rebuilds its pair list about once per step at 1e4 (K = 45): the new
    # Jacobian takes over the old one's storage (no fresh 150 MB of page faults), zeroed;
    # a pattern beyond its 10 % headroom gets new storage
    old = BlockJacobian.from_pairs(*_ring_pairs(40, 3), 5)
    old.blocks[:] = 1.0
    new = BlockJacobian.from_pairs(*_ring_pairs(40, 3), 5, recycle=old)
    assert np.shares_memory(new.blocks, old.blocks) and not np.any(new.blocks)
    assert not old.in_use()  # the old Jacobian gave its storage away
    wider = BlockJacobian.from_pairs(*_ring_pairs(40, 6), 5, recycle=new)
    assert not np.shares_memory(wider.blocks, new.blocks) and not np.any(wider.blocks)
    assert wider.blocks.shape == (40 * 13, 5, 5)


def test_a_stale_newton_matrix_raises_instead_of_reading_newer_values():
    # every Newton matrix of one Jacobian reads the Jacobian's values and shares one buffer of
    # block rows: a matrix used after a refill, after another matrix overwrote that buffer, or
    # after a newer Jacobian took the storage over, would silently hold the newer numbers
    jac = BlockJacobian.from_pairs(*_ring_pairs(12, 2), 5)
    jac.blocks[:] = 1.0
    first = jac.newton_system(0.3)
    rows = first.block_rows()
    second = jac.newton_system(0.6)
    second.block_rows()  # the shared buffer now holds I - 0.6 D
    with pytest.raises(RuntimeError, match="overwritten"):
        first.block_rows()
    assert np.shares_memory(second.block_rows().blocks, rows.blocks)
    built = second.csr()  # CSR is a copy: built before a refill, it stays valid after it
    jac.zero()
    assert second.csr() is built
    with pytest.raises(RuntimeError, match="refilled"):
        first.csr()  # built after the refill: from values first was not made of
    third = jac.newton_system(0.3)
    third.block_rows()
    newer = BlockJacobian.from_pairs(*_ring_pairs(12, 2), 5, recycle=jac)
    with pytest.raises(RuntimeError, match="taken over"):
        jac.newton_system(0.3).csr()
    third.block_rows()  # the buffer is the newer Jacobian's now, but not yet written by it
    newer.newton_system(0.3).block_rows()
    with pytest.raises(RuntimeError, match="overwritten"):
        third.block_rows()
