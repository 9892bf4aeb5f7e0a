"""Discrete conservation properties of the assembled SPH rates (Physics.rates).

All pair terms are antisymmetric per pair (momentum) and their work matches the heating
term by term (energy), so these hold to round-off for *any* particle configuration,
however noisy: random sets are the hardest case.  "Round-off" bounds are 1e-12 relative
to the sum of magnitudes: a few hundred terms of relative error 1e-16 each.
"""
from __future__ import annotations

import numpy as np
import pytest

from isfaa.kernels import get_kernel
from isfaa.neighbours import build_neighbour_list
from isfaa.particles import ParticleSet
from isfaa.physics import ArtificialViscosity, Continuity, Physics, PressureForce
from isfaa.physics.density import consistent_density
from isfaa.physics.eos import IdealGas
from isfaa.physics.gravity import DirectGravity
from isfaa.timing import Timers

NAMES = ("cubic_spline", "wendland_c2")
# h = ETA (m/rho)^(1/d).  1.5 (~28 neighbours in 2D) rather than the usual 1.2: on random
# sets the plain fixed point in consistent_density contracts only by |1 - Omega_i|, and
# at 1.2 single particles with Omega ~ 0.04 stall it (seen for Wendland C2 in 2D)
ETA = 1.5
ROUND_OFF = 1e-12


def random_particles(name, dim, periodic, seed, n=300):
    """Random positions in the unit box, masses +-20 %, random velocities and u;
    (rho, h) from the consistent summation density."""
    rng = np.random.default_rng(seed)
    kernel = get_kernel(name, dim)
    lo = np.zeros(dim)
    periods = np.ones(dim) if periodic else np.zeros(dim)
    pos = rng.random((n, dim))
    mass = rng.uniform(0.8, 1.2, n) / n
    h0 = np.full(n, ETA * (1.0 / n) ** (1.0 / dim))
    # tol 1e-6: slowly converging particles (see ETA); none of the identities below
    # depends on how well (rho, h) are converged
    rho, h = consistent_density(pos, mass, h0, kernel, ETA, periods, lo, tol=1e-6, max_iter=400)
    p = ParticleSet(pos=pos, vel=rng.normal(size=(n, dim)), mass=mass, u=rng.uniform(0.5, 1.5, n), rho=rho, h=h)
    nl = build_neighbour_list(p.pos, p.h, periods, lo, skin=0.1)
    return kernel, p, periods, nl


def all_terms(balsara=False):
    return (Continuity(), PressureForce(), ArtificialViscosity(alpha=1.0, beta=2.0, balsara=balsara))


def relative_momentum_residual(p, acc):
    ma = p.mass[:, None] * acc
    return np.abs(ma.sum(axis=0)).max() / np.sum(p.mass * np.linalg.norm(acc, axis=1))


CONFIGS = [(2, True, False), (3, True, False), (2, False, True), (3, False, True)]
CONFIG_IDS = ["2d-periodic", "3d-periodic", "2d-open-gravity", "3d-open-gravity"]


@pytest.mark.parametrize("balsara", [False, True], ids=["plain", "balsara"])
@pytest.mark.parametrize("dim,periodic,with_gravity", CONFIGS, ids=CONFIG_IDS)
@pytest.mark.parametrize("name", NAMES)
def test_total_momentum_rate_vanishes(name, dim, periodic, with_gravity, balsara):
    kernel, p, periods, nl = random_particles(name, dim, periodic, seed=dim)
    grav = DirectGravity(kernel) if with_gravity else None
    physics = Physics(kernel, periods, IdealGas(5.0 / 3.0), all_terms(balsara), grav)
    rates, state = physics.rates(p, nl, Timers())
    assert np.all(np.isfinite(rates.acc)) and np.abs(rates.acc).max() > 0.0
    assert state is not None and np.all(state.pressure > 0)
    assert relative_momentum_residual(p, rates.acc) < ROUND_OFF
    if with_gravity:
        assert np.all(rates.potential < 0.0)  # the potential was filled in (3D and 2D here)


@pytest.mark.parametrize("periodic", [True, False], ids=["periodic", "open"])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_total_energy_rate_vanishes(name, dim, periodic):
    kernel, p, periods, nl = random_particles(name, dim, periodic, seed=10 + dim)
    physics = Physics(kernel, periods, IdealGas(5.0 / 3.0), all_terms())
    rates, _ = physics.rates(p, nl, Timers())
    kinetic = p.mass * np.sum(p.vel * rates.acc, axis=1)
    thermal = p.mass * rates.du
    total = np.sum(np.abs(kinetic) + np.abs(thermal))
    assert total > 0.0
    assert abs(np.sum(kinetic + thermal)) < ROUND_OFF * total


def _gravity_energy_rate(kernel, p, periods, nl, grad_h_terms, step=1e-5):
    """(sum_i m_i v_i . a_i, dE_pot/dt) with gravity of adaptive softening and continuity:
    dE_pot/dt by a central difference along the rates, r + s v, rho + s drho/dt,
    h = ETA (m/rho)^(1/d) (the softening follows the evolved density)."""
    physics = Physics(kernel, periods, None, (Continuity(),), DirectGravity(kernel, grad_h_terms=grad_h_terms))
    rates, _ = physics.rates(p, nl, Timers())

    def e_pot(s):
        q = p.copy()
        q.pos += s * q.vel
        q.rho += s * rates.drho
        q.h = ETA * (q.mass / q.rho) ** (1.0 / p.dim)
        return 0.5 * np.sum(q.mass * physics.rates(q, nl, Timers())[0].potential)

    return np.sum(p.mass[:, None] * p.vel * rates.acc), (e_pot(step) - e_pot(-step)) / (2 * step)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_adaptive_softening_conserves_energy_with_its_grad_h_terms(name, dim):
    # Softening eps_i = h_i(rho_i) changes E_pot as rho changes; the grad-h (zeta) force of
    # Price & Monaghan (2007) returns that change, so sum m v.a + dE_pot/dt = 0 for any
    # configuration (gravity/softening_terms.py).  1e-6: measured 3e-9 (2D) to 1.6e-7 (3D)
    # of the work, the 3D floor (1.2e-7 for steps 1e-6 to 1e-5) being the tabulated
    # d psi/d eps against the derivative of the tabulated potential (~3e-8 of a term that is
    # 2-6x the work on these sets); without the terms 7.0e-3 (2D) to 5.6 (3D) of the work
    # is missing (measured), which the last assertion keeps in sight.
    kernel, p, periods, nl = random_particles(name, dim, periodic=False, seed=20 + dim)
    work, de_pot = _gravity_energy_rate(kernel, p, periods, nl, grad_h_terms=True)
    assert abs(work) > 0.0
    assert abs(work + de_pot) < 1e-6 * abs(work)
    work_without, de_pot_without = _gravity_energy_rate(kernel, p, periods, nl, grad_h_terms=False)
    assert de_pot_without == pytest.approx(de_pot, rel=1e-12)  # the terms do not touch E_pot
    assert abs(work_without + de_pot_without) > 1e-3 * abs(work_without)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_viscous_heating_non_negative(name, dim):
    kernel, p, periods, nl = random_particles(name, dim, True, seed=20 + dim)
    physics = Physics(kernel, periods, IdealGas(5.0 / 3.0), (ArtificialViscosity(alpha=1.0, beta=2.0),))
    rates, _ = physics.rates(p, nl, Timers())
    # every pair contributes (1/2) m_j Pi_ij v_ij.grad W~ >= 0, so each particle's sum is >= 0
    # exactly (no tolerance); random velocities make some approaching pair for most particles
    assert np.all(rates.du >= 0.0)
    assert np.mean(rates.du > 0.0) > 0.9
    assert np.all(rates.drho == 0.0)  # no continuity term enabled
    # viscosity alone still conserves momentum and energy (round-off)
    assert relative_momentum_residual(p, rates.acc) < ROUND_OFF
    kinetic = p.mass * np.sum(p.vel * rates.acc, axis=1)
    assert abs(np.sum(kinetic + p.mass * rates.du)) < ROUND_OFF * np.sum(p.mass * rates.du)
    assert np.all(rates.max_mu >= 0.0) and rates.max_mu.max() > 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_viscosity_off_for_receding_pairs(dim):
    """Homologous expansion v = x: every pair recedes, so Pi_ij = 0 identically;
    contraction v = -x: every pair approaches, every particle with a neighbour heats."""
    kernel, p, periods, nl = random_particles("cubic_spline", dim, False, seed=30 + dim)
    physics = Physics(kernel, periods, IdealGas(5.0 / 3.0), (ArtificialViscosity(),))
    p.vel = p.pos.copy()
    rates, _ = physics.rates(p, nl, Timers())
    assert np.all(rates.acc == 0.0) and np.all(rates.du == 0.0) and np.all(rates.max_mu == 0.0)
    p.vel = -p.pos.copy()
    rates, _ = physics.rates(p, nl, Timers())
    assert np.all(rates.du > 0.0)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_adiabatic_heating_matches_continuity(name, dim):
    kernel, p, periods, nl = random_particles(name, dim, True, seed=40 + dim)
    physics = Physics(kernel, periods, IdealGas(1.4), (Continuity(), PressureForce()))
    rates, state = physics.rates(p, nl, Timers())
    expected = state.pressure / p.rho**2 * rates.drho
    assert np.abs(expected).max() > 0.0
    # du_i = P_i/(Omega_i rho_i^2) * S_i and drho_i = S_i/Omega_i with the same sum S_i:
    # equal up to a few roundings per particle (1e-12 relative, 1e-14 of the largest as floor)
    np.testing.assert_allclose(rates.du, expected, rtol=1e-12, atol=1e-14 * np.abs(expected).max())


@pytest.mark.parametrize("dim,per_axis", [(2, 16), (3, 8)])
@pytest.mark.parametrize("name", NAMES)
def test_uniform_lattice_at_rest_is_in_equilibrium(name, dim, per_axis):
    kernel = get_kernel(name, dim)
    axis = (np.arange(per_axis) + 0.5) / per_axis
    pos = np.stack([a.ravel() for a in np.meshgrid(*([axis] * dim), indexing="ij")], axis=1) + 0.013
    n = len(pos)
    periods, lo = np.ones(dim), np.zeros(dim)
    mass = np.full(n, 1.0 / n)
    rho, h = consistent_density(pos, mass, np.full(n, ETA / per_axis), kernel, ETA, periods, lo)
    # all particles are equivalent on a periodic lattice: same rho and h to round-off
    # (1e-12; measured 2e-15)
    assert np.ptp(rho) < 1e-12 * rho.mean() and np.ptp(h) < 1e-12 * h.mean()
    p = ParticleSet(pos=pos, vel=np.zeros((n, dim)), mass=mass, u=np.ones(n), rho=rho, h=h)
    nl = build_neighbour_list(p.pos, p.h, periods, lo, skin=0.1)
    physics = Physics(kernel, periods, IdealGas(5.0 / 3.0), all_terms())
    rates, state = physics.rates(p, nl, Timers())
    assert np.all(rates.drho == 0.0)  # v = 0: every term of the sum is exactly zero
    assert np.all(rates.du == 0.0)
    # pressure acceleration scale P/(rho h); the lattice makes the pair sum cancel in
    # +-r_ij pairs, up to round-off of the wrapped separations (1e-10; measured 1e-15)
    scale = state.pressure.max() / (rho.max() * h.max())
    assert np.abs(rates.acc).max() < 1e-10 * scale


def test_gravity_only_needs_no_neighbours_and_runs_no_pair_sections():
    kernel, p, _, _ = random_particles("cubic_spline", 3, False, seed=50, n=200)
    grav = DirectGravity(kernel)
    physics = Physics(kernel, np.zeros(3), None, (), grav)
    assert not physics.needs_pairs and physics.names == ("gravity",)
    timers = Timers()
    rates, state = physics.rates(p, None, timers)
    assert state is None  # no EOS evaluated
    for section in ("neighbours", "continuity", "pressure", "viscosity", "eos", "kernel_gradients"):
        assert section not in timers.seconds and section not in timers.calls
    assert timers.calls == {"gravity": 1}
    acc, phi = grav.accelerations(p.pos, p.mass, p.h, np.zeros(3))
    np.testing.assert_array_equal(rates.acc, acc)  # same computation: bit-identical
    np.testing.assert_array_equal(rates.potential, phi)
    assert np.all(rates.drho == 0.0) and np.all(rates.du == 0.0)
    assert relative_momentum_residual(p, rates.acc) < ROUND_OFF


def test_pressure_terms_without_eos_rejected():
    kernel = get_kernel("cubic_spline", 2)
    with pytest.raises(ValueError, match="equation of state"):
        Physics(kernel, np.ones(2), None, (PressureForce(),))


def test_continuity_is_time_derivative_of_summation_density():
    """With the grad-h factor Omega, drho/dt from the continuity equation is the time
    derivative of the self-consistent summation density rho(h(rho)) (Springel & Hernquist
    2002): compare with a central difference in time of consistent_density."""
    name, dim, n = "cubic_spline", 2, 256
    kernel = get_kernel(name, dim)
    rng = np.random.default_rng(0)
    periods, lo = np.ones(dim), np.zeros(dim)
    pos = rng.random((n, dim))
    vel = rng.normal(size=(n, dim))
    mass = np.full(n, 1.0 / n)
    h0 = np.full(n, ETA / np.sqrt(n))
    rho, h = consistent_density(pos, mass, h0, kernel, ETA, periods, lo, tol=1e-13, max_iter=1000)
    p = ParticleSet(pos=pos, vel=vel, mass=mass, u=np.ones(n), rho=rho, h=h)
    nl = build_neighbour_list(p.pos, p.h, periods, lo, skin=0.1)
    rates, _ = Physics(kernel, periods, None, (Continuity(),)).rates(p, nl, Timers())
    dt = 1e-6
    later, _ = consistent_density(np.mod(pos + dt * vel, 1.0), mass, h, kernel, ETA, periods, lo,
                                  tol=1e-14, max_iter=1000)
    earlier, _ = consistent_density(np.mod(pos - dt * vel, 1.0), mass, h, kernel, ETA, periods, lo,
                                    tol=1e-14, max_iter=1000)
    fd = (later - earlier) / (2.0 * dt)
    # 1e-6 of max |drho/dt|: central-difference truncation ~5e3 dt^2 (scales as dt^2 from
    # dt = 1e-3) plus the fixed-point residual 1e-14 / dt ~ 1e-8; measured 4e-9.  Leaving out
    # Omega (0.40..1.44 here) gives errors of 0.4, so the grad-h factor is really tested
    np.testing.assert_allclose(rates.drho, fd, rtol=0.0, atol=1e-6 * np.abs(rates.drho).max())
