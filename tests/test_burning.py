"""The carbon-burning network (isfaa/physics/burning/): the generated network data, dY/dt
and eps_nuc against pynucastro 3.2's own network, the exact Y/T/rho derivatives against
finite differences, the backward-Euler burn of a step, the composition parser, the
nuclear-heating = neutrino-loss crossing of GUIDE.md section 7 and the step bound.

Reference: pynucastro 3.2 ``network_helper(['p', 'he4', 'c12', 'o16', 'ne20', 'na23',
'mg24'], use_tabular_rates=False)`` (REACLIB, Cyburt et al. 2010, ApJS 189, 240; reverse
rates by detailed balance), the network ``make_network.py`` reads, evaluated with
``evaluate_ydots`` / ``evaluate_energy_generation`` and its own screening functions.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pynucastro as pyna
import pytest
from pynucastro.screening import chugunov_2007 as pyna_chugunov_2007
from pynucastro.screening import screen5 as pyna_screen5

from isfaa.physics.burning import make_network
from isfaa.physics.burning.burn import TOLERANCE
from isfaa.physics.burning.neutrinos import neutrino_loss
from isfaa.physics.burning.rates import SCREENING_CODES, assemble_rhs, energy_rate, load_network, rate_constants, zone_rhs
from isfaa.physics.burning.source import CompositionError, NuclearBurning

# pynucastro has no partition-function table for p, 4He, 12C (first excited states >= 4.4
# MeV, unpopulated below ~3e9 K: G = 1) and warns whenever a derived rate involving them runs
pytestmark = pytest.mark.filterwarnings("ignore:.*partition function is not supported:UserWarning")

EPS = np.finfo(float).eps
NET = load_network()
SCREEN_FUNCS = {"chugunov_2007": pyna_chugunov_2007, "screen5": pyna_screen5, "none": None}
RHOS = (1e6, 1e8, 2.6e9, 3e9)
TEMPS = (3e8, 6e8, 1e9)
# C/O with traces of every species (mass fractions, summing to 1 exactly), in the
# network's species order p, he4, c12, o16, ne20, na23, mg24
X_TRACES = np.array([1e-4, 2e-4, 0.5, 0.49, 4e-3, 1e-3, 4.7e-3])
X_CO = np.array([0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 0.0])
X_ASH = np.array([0.0, 0.0, 0.3, 0.6, 0.05, 0.0, 0.05])
Y_TRACES = X_TRACES / NET.a


@pytest.fixture(scope="module")
def generated():
    """``make_network.network_source()`` and the pynucastro network it read (captured
    from its own ``network_helper`` call, which it only reads: one ~8 s build, not two)."""
    built = []
    helper = pyna.network_helper

    def capture(*args, **kwargs):
        built.append(helper(*args, **kwargs))
        return built[-1]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pyna, "network_helper", capture)
        text = make_network.network_source()
    assert len(built) == 1
    return text, built[0]


@pytest.fixture(scope="module")
def pynet(generated):
    """pynucastro's network, its nuclei in our species order, and the traces composition."""
    net = generated[1]
    nuclei = list(net.unique_nuclei)
    assert [str(n).lower() for n in nuclei] == list(NET.species)
    comp = pyna.Composition(nuclei)
    for nuc, x in zip(nuclei, X_TRACES):
        comp.set_nuc(nuc, x)
    np.testing.assert_array_equal(np.array([comp.get_molar()[n] for n in nuclei]), Y_TRACES)
    return net, nuclei, comp


def _pyna_ydot(pynet, rho, temp, screening):
    net, nuclei, comp = pynet
    state = pyna.ThermoState(rho=rho, T=temp, comp=comp)
    ydots = net.evaluate_ydots(state, screen_func=SCREEN_FUNCS[screening])
    return np.array([ydots[n] for n in nuclei])


# -- 1. the generated module is current -----------------------------------------------
def test_network_data_is_current(generated, monkeypatch, tmp_path):
    """``make_network --check``: the text pynucastro 3.2 generates is the committed
    ``network_data.py`` (exactly), and ``--check`` reports a stale file (exit 1) without
    rewriting it."""
    text = generated[0]
    assert text == make_network.TARGET.read_text()
    monkeypatch.setattr(make_network, "network_source", lambda: text)
    assert make_network.main(["--check"]) == 0
    stale = tmp_path / "network_data.py"
    stale.write_text(text.replace("REACTIONS = (", "REACTIONS = (\n", 1))
    monkeypatch.setattr(make_network, "TARGET", stale)
    assert make_network.main(["--check"]) == 1
    assert stale.read_text() != text
    # GUIDE.md 7: 18 rates, both 12C+12C channels, 12C+16O, 9 reverse (derived) rates
    assert len(NET.names) == 18
    assert {"C12_C12_to_p_Na23_reaclib", "C12_C12_to_He4_Ne20_reaclib", "O16_C12_to_He4_Mg24_reaclib"} <= set(NET.names)
    assert sum(name.endswith("_derived") for name in NET.names) == 9


# -- 2. dY/dt against pynucastro ------------------------------------------------------
@pytest.mark.parametrize("screening", list(SCREEN_FUNCS))
def test_ydot_matches_pynucastro(pynet, screening):
    """Same REACLIB sets, prefactors, density exponents and screening as pynucastro: max
    |dY/dt - ref| / max |ref| measured <= 1.1e-13 (the 1e-13 at 1e9 K is pynucastro's
    23Na partition function in the reverse 20Ne(a,p)23Na rate, see the next test; below it
    ~1e-15).  1e-12 leaves room for libm differences only."""
    worst = 0.0
    for rho in RHOS:
        for temp in TEMPS:
            ref = _pyna_ydot(pynet, rho, temp, screening)
            got = zone_rhs(NET, rho, temp, Y_TRACES, screening)[0]
            err = np.max(np.abs(got - ref)) / np.max(np.abs(ref))
            assert err <= 1e-12, (rho, temp, err)
            worst = max(worst, err)
    print(f"{screening}: max relative dY/dt difference {worst:.2e}")


@pytest.mark.parametrize("screening", list(SCREEN_FUNCS))
def test_ydot_differs_at_2e9K_only_by_partition_functions(pynet, screening):
    """Our reverse rates drop the nuclear partition functions (``make_network.py``);
    pynucastro's carry them: ln G(23Na) = 0.11, ln G(24Mg) = 1.8e-3, ln G(20Ne) = 3.8e-4
    at 2e9 K (pynucastro's tables), chiefly through the reverse 20Ne(a,p)23Na rate.  At 2e9 K
    the difference is measured 3.4e-7..7.0e-7 of max |dY/dt| (this mix, all rho); the
    bound 2e-6 is the brief's measured ~1.6e-6 (another mix) with margin.  With pynucastro's
    partition functions switched off (``DerivedRate.use_pf``) the difference at 2e9 and 3e9
    K is round-off (measured <= 1.3e-14; bound 1e-13), so the partition functions are the
    whole difference."""
    net = pynet[0]
    derived = [r for r in net.get_rates() if isinstance(r, pyna.rates.DerivedRate)]
    assert len(derived) == 9
    for rho in RHOS:
        ref = _pyna_ydot(pynet, rho, 2e9, screening)
        got = zone_rhs(NET, rho, 2e9, Y_TRACES, screening)[0]
        assert np.max(np.abs(got - ref)) <= 2e-6 * np.max(np.abs(ref)), rho
    try:
        for r in derived:
            r.use_pf = False
        for rho in RHOS:
            for temp in (2e9, 3e9):
                ref = _pyna_ydot(pynet, rho, temp, screening)
                got = zone_rhs(NET, rho, temp, Y_TRACES, screening)[0]
                assert np.max(np.abs(got - ref)) <= 1e-13 * np.max(np.abs(ref)), (rho, temp)
    finally:
        for r in derived:
            r.use_pf = True


# -- 3. eps_nuc against pynucastro ----------------------------------------------------
@pytest.mark.parametrize("screening", list(SCREEN_FUNCS))
def test_energy_rate_matches_pynucastro(pynet, screening):
    """eps_nuc = -N_A c^2 sum_k m_k dY_k/dt.  pynucastro sums with the total nuclear
    masses (m c^2 ~ 1e4 MeV a nucleus for Q ~ 5 MeV), so its sum cancels by a factor
    cond = sum |m_k dY_k/dt| / |sum m_k dY_k/dt| (measured 6e3..1.5e4), and its value
    carries the dY/dt differences (<= 1.1e-13 of max |dY/dt|, above) and its own round-off
    times cond; ours subtracts A_k m(12C)/12 first.  Bound: 1e-13 cond (measured max
    |diff| / eps_nuc = 1.5e-12, and / (eps_nuc cond) = 1.7e-16).  pynucastro's weak-rate
    neutrino term is zero here (no tabular rates)."""
    net, nuclei, comp = pynet
    masses = np.array([n.mass for n in nuclei])
    worst = 0.0
    for rho in RHOS:
        for temp in TEMPS:
            state = pyna.ThermoState(rho=rho, T=temp, comp=comp)
            ref, enu = net.evaluate_energy_generation(state, screen_func=SCREEN_FUNCS[screening],
                                                      return_enu=True)
            assert enu == 0.0
            ydot_ref = _pyna_ydot(pynet, rho, temp, screening)
            cond = np.sum(np.abs(masses * ydot_ref)) / abs(np.sum(masses * ydot_ref))
            got = energy_rate(NET, zone_rhs(NET, rho, temp, Y_TRACES, screening)[0])
            err = abs(got - ref) / abs(ref)
            assert err <= 1e-13 * cond, (rho, temp, err, cond)
            worst = max(worst, err / cond)
    print(f"{screening}: max |eps diff| / (eps cond) {worst:.2e}")


# -- 4. exact derivatives -------------------------------------------------------------
def _central(f, x, h):
    return (f(x * (1 + h)) - f(x * (1 - h))) / (2 * h * x)


@pytest.mark.parametrize("screening", list(SCREEN_FUNCS))
def test_temperature_and_density_derivatives(screening):
    """d(dY/dt)/dT and d/drho at fixed Y against central differences (relative step
    1e-6: truncation ~1e-12 (d ln R / d ln T)^2 ~ 1e-9 for the T^30 of 12C+12C, round-off
    ~1e-10): max |exact - FD| / max |exact| over species, measured <= 5.3e-10; bound 1e-6.
    Per species the net rates of p and 4He cancel between fast channels, so the error is
    normalised by the vector's largest entry."""
    worst = 0.0
    for rho in RHOS:
        for temp in TEMPS:
            _, _, d_t, d_rho = zone_rhs(NET, rho, temp, Y_TRACES, screening)
            fd_t = _central(lambda t: zone_rhs(NET, rho, t, Y_TRACES, screening)[0], temp, 1e-6)
            fd_rho = _central(lambda r: zone_rhs(NET, r, temp, Y_TRACES, screening)[0], rho, 1e-6)
            for exact, fd in ((d_t, fd_t), (d_rho, fd_rho)):
                err = np.max(np.abs(exact - fd)) / np.max(np.abs(exact))
                assert err <= 1e-6, (rho, temp, err)
                worst = max(worst, err)
    print(f"{screening}: max relative d/dT, d/drho error {worst:.2e}")


def _fd_jacobian(rho, temp, screening, h=1e-4):
    """Central differences of dY/dt in each Y_j, relative step h = 1e-4 (dY/dt is a cubic
    in Y times exp(ln f(n_e)): truncation ~h^2 = 1e-8), and each entry's round-off,
    10 eps S_k / (h Y_j) with S_k = sum_j |J_kj| Y_j >= sum_r |nu_kr R_r| (the terms
    dY_k/dt sums: p's and 4He's cancel between fast channels)."""
    _, jac, _, _ = zone_rhs(NET, rho, temp, Y_TRACES, screening)
    fd = np.empty_like(jac)
    for j in range(NET.n_species):
        yp, ym = Y_TRACES.copy(), Y_TRACES.copy()
        yp[j] *= 1 + h
        ym[j] *= 1 - h
        fd[:, j] = (zone_rhs(NET, rho, temp, yp, screening)[0]
                    - zone_rhs(NET, rho, temp, ym, screening)[0]) / (2 * h * Y_TRACES[j])
    roundoff = 10 * EPS * np.outer(np.abs(jac) @ Y_TRACES, 1 / (h * Y_TRACES))
    return jac, fd, roundoff


def test_composition_derivatives_chugunov():
    """Chugunov 2007's composition dependence (through n_e = rho sum Z Y / m_u) is in d/dY
    exactly: every column, max_k |J_kj - FD_kj| / max_k |J_kj| measured <= 9.3e-8 (FD
    truncation and round-off); bound 1e-6.  Without screening d/dY is exact to the same
    bound, plus each entry's FD round-off (columns of frozen captures, e.g. 24Mg's at
    3e8 K ~ 1e-150, are round-off only)."""
    worst = 0.0
    for rho in RHOS:
        for temp in TEMPS:
            jac, fd, _ = _fd_jacobian(rho, temp, "chugunov_2007")
            err = np.max(np.abs(jac - fd), axis=0) / np.max(np.abs(jac), axis=0)
            assert np.all(err <= 1e-6), (rho, temp, err)
            worst = max(worst, err.max())
            jac, fd, roundoff = _fd_jacobian(rho, temp, "none")
            assert np.all(np.abs(jac - fd) <= 1e-6 * np.max(np.abs(jac), axis=0) + roundoff), (rho, temp)
    print(f"chugunov_2007 d/dY: max column-relative error {worst:.2e}")


def test_composition_derivatives_screen5():
    """screen5's composition dependence (zbar, z2bar, ytot) is left out of d/dY by design
    (``rates.rhs``: only Newton's matrix sees it; its T and rho derivatives are exact,
    ``test_temperature_and_density_derivatives``).  The part left out is not small per
    entry: |J_kj - FD_kj| Y_j / S_k (S_k the row's rate sum, ``_fd_jacobian``) reaches
    0.45 (24Mg's row, 12C's column, 3e9 g/cc, 3e8 K), and max |J - FD| / max |J| over the
    matrix is 1.9e-3 (the (p, 24Mg) entry, same state), above the 1e-3 once estimated.  What it costs is
    Newton's convergence: with M = I - dt J, each Newton step contracts the error by the
    spectral radius of M^-1 dt (J_FD - J), measured <= 1.6e-2 for dt <= 1 s on this grid
    (bound 0.05: at most ~1 extra iteration to the 1e-12 tolerance) but 0.77 at dt = 1e3 s
    and up to ~500 (no local convergence) at 1e6 s, 2.6-3e9 g/cc (reported)."""
    worst_matrix, worst_rho = 0.0, 0.0
    for rho in RHOS:
        for temp in TEMPS:
            jac, fd, _ = _fd_jacobian(rho, temp, "screen5")
            worst_matrix = max(worst_matrix, np.max(np.abs(jac - fd)) / np.max(np.abs(jac)))
            for dt in (1e-6, 1e-3, 1.0):
                m = np.eye(NET.n_species) - dt * jac
                contraction = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(m, dt * (fd - jac)))))
                assert contraction <= 0.05, (rho, temp, dt, contraction)
                worst_rho = max(worst_rho, contraction)
    print(f"screen5 d/dY: max matrix-relative error {worst_matrix:.2e}, Newton contraction "
          f"(dt <= 1 s) {worst_rho:.2e}")
    # the part left out is screening's only: the FD of the unscreened rates is d/dY exactly
    # (test_composition_derivatives_chugunov), and screen5's matrix differs from FD by
    # more than FD's own error (1e-7 relative)
    assert worst_matrix > 1e-5


# -- 5. the burn of a step -----------------------------------------------------------
# three particles: C/O with traces at the pre-ignition centre (MAESTROeX wdconvect,
# GUIDE.md 7), pure C/O at 1e8 g/cc and 9e8 K, an O-rich ash mix at 3e9 g/cc and 1.2e9 K
BURN_X = np.array([X_TRACES, X_CO, X_ASH])
BURN_RHO = np.array([2.6e9, 1e8, 3e9])
BURN_T = np.array([6e8, 9e8, 1.2e9])
# (at dt = 1e3 s the first particle's backward-Euler burn converges to a root with
# negative abundances: it solves G(Y) = 0 all the same, see
# test_burn_far_beyond_the_burning_time)


def _burn(burning, x0, rho, temp, dt, rho0=None, temp0=None, **kwargs):
    """``NuclearBurning.step`` from X0 at (rho0, T0) (default: the end state) to (rho, T)."""
    start = burning.start(x0, rho if rho0 is None else rho0, temp if temp0 is None else temp0, dt)
    return burning.step(start, rho, temp, **kwargs)


def _eps_nu(burning, xmass, rho, temp):
    _, abar, zbar = burning.moments(xmass)
    return np.array([neutrino_loss(r, t, a, z)[0] for r, t, a, z in zip(rho, temp, abar, zbar)])


def _weighted_rhs(burning, rho, temp, y, weights):
    """sum_r stoich_r w_r R_r(Y, rho, T) and its d/dY (the burn's theta-weighted rates),
    from the rate constants of ``rates.py`` (Chugunov screening: its plasma, n_e ~ sum Z Y,
    is the start's exactly, since every reaction conserves charge)."""
    net, ns, nr = NET, NET.n_species, len(NET.names)
    k, dk_dt, dk_drho = np.empty(nr), np.empty(nr), np.empty(nr)
    rate_constants(float(rho), float(temp), y, net.z, net.reactants, net.prefactor, net.dens_exp, net.set_start,
                   net.sets, net.screen, net.pairs, SCREENING_CODES[burning.screening], k, dk_dt, dk_drho,
                   np.empty((len(net.pairs), 4)))
    ydot, jac = np.empty(ns), np.empty((ns, ns))
    assemble_rhs(y, k * weights, net.reactants, net.stoich, ydot, jac, True)
    return ydot, jac


def _check_burn(burning, x0, rho0, temp0, rho, temp, dt):
    """(a) the returned Y1 solves the theta-method with a weight theta_r per reaction
        G(Y1) = Y1 - Y0 - dt sum_r stoich_r [theta_r R_r(Y1, rho, T) + (1 - theta_r) R_r(Y0, rho0, T0)] = 0
    (``burn.py``: the light particles' captures backward Euler, the rest ``theta``);
    (b) sum X = 1; (c) S = -N_A c^2 sum_k m_k (Y1 - Y0) - dt [theta eps_nu(rho, T) + (1 -
    theta) eps_nu(rho0, T0)], eps_nu at the start composition's abar, zbar."""
    theta, w = burning.theta, burning.theta * dt
    weights = burning.reaction_theta
    res = _burn(burning, x0, rho, temp, dt, rho0, temp0)
    y0, y1 = x0 / NET.a, res.xmass / NET.a
    e_nu = w * _eps_nu(burning, x0, rho, temp) + (1 - theta) * dt * _eps_nu(burning, x0, rho0, temp0)
    for i in range(len(temp)):
        ydot, jac = _weighted_rhs(burning, rho[i], temp[i], y1[i], weights)
        ydot0, jac0 = _weighted_rhs(burning, rho0[i], temp0[i], y0[i], 1.0 - weights)
        ydot, jac = ydot * dt / w, jac * dt / w  # the end's share, so that w ydot = dt sum theta_r ...
        g = y1[i] - y0[i] - w * ydot - dt * ydot0
        # (a) to the burn's own Newton tolerance: the correction G still asks for, (I - w
        # J)^-1 G, is below TOLERANCE (max |dX| of an update; measured <= 3.6e-16), and G
        # itself is what an update of that size leaves, |I - w J| TOLERANCE / A (large
        # where w J >> 1: convergence from zero abundances is not quadratic), plus the
        # round-off of evaluating G, eps (|Y1| + |Y0| + dt sum_r |nu R_r|), the rate sums
        # bounded by |J| |Y|
        m = np.eye(NET.n_species) - w * jac
        correction = np.linalg.solve(m, -g)
        assert np.max(np.abs(correction) * NET.a) <= TOLERANCE, i
        rate_sums = w * np.abs(jac) @ np.abs(y1[i]) + dt * np.abs(jac0) @ y0[i]
        bound = np.abs(m) @ (TOLERANCE / NET.a) + 16 * EPS * (np.abs(y1[i]) + y0[i] + rate_sums)
        assert np.all(np.abs(g) <= bound), (i, g, bound)
        # (b) baryons: every reaction conserves A, and so does each Newton update
        # (A . (I - w J) = A); measured |sum X - 1| <= 3.3e-16
        assert abs(res.xmass[i].sum() - 1.0) <= 1e-12
        # (c) equal to the round-off of the sum (Y1 recovered from X1 = A Y1 by one
        # division: an ulp of each Y_k; measured <= 8e-16 relative, 0.05 of this bound)
        expected = -NET.mass_defect @ (y1[i] - y0[i]) - e_nu[i]
        roundoff = 8 * EPS * (np.abs(NET.mass_defect) @ (np.abs(y1[i]) + y0[i]) + e_nu[i])
        assert abs(res.source[i] - expected) <= roundoff, (i, res.source[i], expected)
        # the same sneut5 evaluations (measured identical at theta = 1, an ulp apart at 1/2:
        # the start's term is summed in another order; 1e-14 allows that)
        assert res.e_nu[i] == pytest.approx(e_nu[i], rel=1e-14, abs=0.0)
    # the run's bookkeeping: released energy (erg) = sum m (S + e_nu), to round-off
    mass = np.array([1e27, 2e27, 3e27])[:len(temp)]
    assert res.released(mass, x0, NET) == pytest.approx(np.sum(mass * (res.source + res.e_nu)), rel=1e-12)
    assert res.lost(mass) == pytest.approx(np.sum(mass * e_nu), rel=1e-14)
    return res


@pytest.mark.parametrize("dt", [1e-6, 1e-3, 1.0, 1e3])
def test_backward_euler_burn_solves_and_conserves(dt):
    """theta = 1 at a fixed state (start = end): G(Y1) = Y1 - Y0 - dt Ydot(Y1, rho, T)."""
    _check_burn(NuclearBurning(theta=1.0), BURN_X, BURN_RHO, BURN_T, BURN_RHO, BURN_T, dt)


@pytest.mark.parametrize("dt", [1e-6, 1e-3])
def test_trapezoidal_burn_solves_and_conserves(dt):
    """theta = 1/2 (the default) from a start state 2 % cooler and 1 % less dense, the
    particles without free protons (see test_trapezoidal_burn_with_free_protons)."""
    burning = NuclearBurning()
    assert burning.theta == 0.5
    _check_burn(burning, BURN_X[1:], 0.99 * BURN_RHO[1:], 0.98 * BURN_T[1:], BURN_RHO[1:], BURN_T[1:], dt)


@pytest.mark.parametrize("dt", [1e-6, 1.0])
def test_trapezoidal_burn_with_free_protons(dt):
    """C/O with 1e-4 free protons, ~1e5 x their quasi-equilibrium: a trapezoidal capture
    would consume (1 - theta) dt R(Y0) >> Y0 from the start (Y_p < 0 for any dt >~ 1e-8 s),
    so the light particles' captures are backward Euler (``burn.py``) and the burn solves."""
    _check_burn(NuclearBurning(), X_TRACES[None], 0.99 * BURN_RHO[:1], 0.98 * BURN_T[:1], BURN_RHO[:1],
                BURN_T[:1], dt)


@pytest.mark.parametrize("theta, dt", [(1.0, 1e-3), (1.0, 1.0), (0.5, 1e-3), (0.5, 1.0)])
def test_burn_energy_derivatives(theta, dt):
    """dS/dT and dS/drho at the step's end (implicit-function theorem at the converged Y)
    against central differences of ``step(...).source`` in the end T and rho, the start
    held, relative step 1e-5 (truncation ~h^2 (d ln S / d ln T)^2 / 6 ~ 1e-8 for d ln S /
    d ln T ~ 25): relative 1e-6, measured <= 1.9e-7 (<= 5e-8 at theta = 1).  Where S is
    small (< 1e13 erg/g: the 6e8 K cases, S ~ 5e8..2e12) the FD is round-off limited:
    S = -sum_k defect_k (Y1_k - Y0_k) is formed from the accumulated Y1, so its absolute
    round-off is ~eps sum_k |defect_k| Y_k (~10 erg/g, a sawtooth in T, measured), over the
    stencil's 2 h x up to 8e-3 of the derivative; there that floor, 4x, is the bound
    (measured errors <= 0.25 of it, e.g. 1.3e-5 and 9.9e-6 for C/O at theta = 1, dt =
    1e-3 s).  theta = 1/2 takes the particles without free protons only."""
    h = 1e-5
    burning = NuclearBurning(theta=theta)
    for x in (X_TRACES, X_CO) if theta == 1.0 else (X_CO, X_ASH):
        for temp in (6e8, 9e8):
            rho = 2.6e9
            x0 = np.repeat(x[None], 3, axis=0)
            start = burning.start(x0, np.full(3, rho), np.full(3, temp), dt)
            by_t = burning.step(start, np.full(3, rho), np.array([temp, temp * (1 + h), temp * (1 - h)]))
            by_rho = burning.step(start, np.array([rho, rho * (1 + h), rho * (1 - h)]), np.full(3, temp))
            floor = 4 * EPS * np.abs(NET.mass_defect) @ (x / NET.a)  # S's round-off (erg/g)
            for res, var, exact in ((by_t, temp, by_t.ds_dt[0]), (by_rho, rho, by_rho.ds_drho[0])):
                fd = (res.source[1] - res.source[2]) / (2 * h * var)
                tol = max(1e-6 * abs(exact), floor / (2 * h * var))
                assert abs(fd - exact) <= tol, (x, temp, var, fd, exact)
                assert tol == 1e-6 * abs(exact) or by_t.source[0] < 1e13  # the floor: small S only


def test_burn_options():
    """``derivatives=False`` (a residual evaluation) gives the same burn and S with NaN
    derivatives (the losses' real evaluation against the complex step's real part:
    round-off); a Newton started from a converged burn (``guess``) returns it to the
    tolerance."""
    for burning in (NuclearBurning(theta=1.0), NuclearBurning()):
        x0, rho, temp = (BURN_X, BURN_RHO, BURN_T) if burning.theta == 1.0 else (BURN_X[1:], BURN_RHO[1:], BURN_T[1:])
        start = burning.start(x0, rho, 0.98 * temp, 1e-3)
        full = burning.step(start, rho, temp)
        bare = burning.step(start, rho, temp, derivatives=False)
        np.testing.assert_array_equal(bare.xmass, full.xmass)
        np.testing.assert_allclose(bare.source, full.source, rtol=1e-14)
        np.testing.assert_allclose(bare.e_nu, full.e_nu, rtol=1e-14)
        assert np.all(np.isnan(bare.ds_dt)) and np.all(np.isnan(bare.ds_drho))
        again = burning.step(start, rho, temp, guess=full)
        assert np.max(np.abs(again.xmass - full.xmass)) <= TOLERANCE


@pytest.mark.parametrize("x0, rho, temp, dt", [
    pytest.param(X_ASH, 1e8, 1e9, 1e6, id="ash-1e8-1e9K-1e6s"),
    pytest.param(X_CO, 2.6e9, 1e9, 1e6, id="CO-2.6e9-1e9K-1e6s", marks=pytest.mark.xfail(
        strict=True, raises=FloatingPointError,
        reason="BUG: I - dt J loses its identity part in round-off once dt |J| >~ 1/eps (6e17 "
               "here: the p and 23Na rows become opposite, an exact zero pivot), and Newton "
               "cannot converge")),
    pytest.param(X_TRACES, 2.6e9, 1e9, 1e6, id="traces-2.6e9-1e9K-1e6s"),  # an update that would go
    # negative takes a tenth of the abundance instead (burn.py): no longer the negative root
    pytest.param(X_TRACES, 2.6e9, 6e8, 1e3, id="traces-2.6e9-6e8K-1e3s", marks=pytest.mark.xfail(
        strict=True, raises=AssertionError,
        reason="BUG: undamped Newton converges to a non-physical root, X(c12) = -2.5e-3, "
               "X(mg24) = 1.0026, at the pre-ignition centre")),
])
def test_burn_far_beyond_the_burning_time(x0, rho, temp, dt):
    """Backward Euler (theta = 1) for dt far beyond the burning time: 120..1e7 times the
    initial carbon time Y_C / |dY_C/dt| (0.14 s for the traces at 1e9 K, 2.6e9 g/cc; 8.4 s
    at 6e8 K; 1.2 s pure C/O; 1.9e3 s the ash at 1e8 g/cc).  It is L-stable and its exact
    solution stays non-negative, so the burn should converge to abundances > -1e-12
    (round-off) with mass fractions summing to 1."""
    res = _burn(NuclearBurning(theta=1.0), x0[None], np.array([rho]), np.array([temp]), dt)
    assert abs(res.xmass.sum() - 1.0) <= 1e-12
    assert res.xmass.min() > -1e-12, res.xmass
    # most of the carbon has burnt (12C+12C is quadratic: backward Euler, like the exact
    # solution Y0 / (1 + k Y0 t), leaves ~1 / (k dt), measured X(12C) = 0.013 here)
    assert res.xmass[0, NET.index("c12")] < 0.1 * x0[NET.index("c12")]


# -- 6. the composition parser --------------------------------------------------------
def test_mass_fractions_parse():
    """'NUCLIDE:FRACTION,...' with the network's names in any case, spaces and a trailing
    comma allowed; the result is exact (0.5 + 0.5 needs no renormalising)."""
    burning = NuclearBurning()
    expected = np.zeros(NET.n_species)
    expected[[NET.index("c12"), NET.index("o16")]] = 0.5
    np.testing.assert_array_equal(burning.mass_fractions("C12:0.5,O16:0.5"), expected)
    np.testing.assert_array_equal(burning.mass_fractions(" c12 : 0.5, o16:0.5 ,"), expected)
    np.testing.assert_array_equal(burning.mass_fractions("HE4:1"), np.eye(NET.n_species)[NET.index("he4")])
    x = burning.mass_fractions("C12:0.3,O16:0.6,Ne20:0.05,Mg24:0.05")
    np.testing.assert_allclose(x, X_ASH, rtol=1e-15, atol=0.0)


@pytest.mark.parametrize("spec, words", [
    ("C13:0.5,O16:0.5", ["'C13:0.5'", "c12", "mg24"]),          # unknown nuclide
    ("C12:0.5,O16:0.4", ["sum to 1", "got sum 0.9"]),            # sum != 1
    ("C12:1.5,O16:-0.5", [">= 0"]),                              # a negative fraction
    ("C12:abc,O16:0.5", ["'abc'", "not a number"]),              # not a number
    ("C12=0.5,O16:0.5", ["'C12=0.5'", "NUCLIDE:FRACTION"]),      # no separator
])
def test_mass_fractions_errors(spec, words):
    with pytest.raises(CompositionError) as info:
        NuclearBurning().mass_fractions(spec)
    for word in words:
        assert word in str(info.value), (spec, str(info.value))


def test_mass_fractions_rejects_nan():
    with pytest.raises(CompositionError):
        NuclearBurning().mass_fractions("C12:nan,O16:0.5")


# -- 7. ignition: nuclear heating = neutrino losses ----------------------------------
@pytest.mark.parametrize("rho, t_quoted", [(1e9, 3.9e8), (2e9, 3.0e8), (2.6e9, 2.4e8), (3e9, 2.1e8)])
def test_heating_equals_neutrino_losses(rho, t_quoted):
    """GUIDE.md section 7 (C/O 50/50, Chugunov 2007 screening, sneut5 losses): eps_nuc =
    eps_nu near T = 3.9e8 K at 1e9 g/cc, 3.0e8 at 2e9, 2.4e8 at 2.6e9, 2.1e8 at 3e9.  The
    crossing by bisection in ln T on ln(eps_nuc / eps_nu) (monotonic: d ln eps_nuc/d ln T
    ~ 30 vs ~ 10) to 1e-9 relative; the quoted 2 significant digits allow +-0.05e8 K
    (1.2-2.4 %).  Measured 3.927e8, 2.975e8, 2.395e8, 2.125e8 K."""
    burning = NuclearBurning()
    x = burning.mass_fractions("C12:0.5,O16:0.5")[None]

    def excess(temp):
        eps_nuc, eps_nu = burning.heating(x, np.array([rho]), np.array([temp]))
        return np.log(eps_nuc[0] / eps_nu[0])

    lo, hi = 1e8, 1e9
    assert excess(lo) < 0.0 < excess(hi)
    while hi / lo - 1 > 1e-9:
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if excess(mid) < 0.0 else (lo, mid)
    print(f"rho {rho:.2g}: crossing at {lo:.4g} K (quoted {t_quoted:.2g})")
    assert abs(lo - t_quoted) <= 0.05e8


# -- 8. the step bound ----------------------------------------------------------------
def test_timestep_bounds_the_temperature_change():
    """dt = min_i max_dlnT T_i / |dT/dt|_i with dT/dt = (eps_nuc - eps_nu) (dT/du)_rho,
    by hand from heating() (same arithmetic: equal to 1e-15)."""
    burning = NuclearBurning(max_dlnT=0.02)
    rho = np.array([2.6e9, 1e8, 3e9, 1e9])
    temp = np.array([6e8, 9e8, 1.2e9, 2e8])  # the last: cold, losses exceed heating
    xmass = np.vstack([BURN_X, X_CO])
    state = SimpleNamespace(temperature=temp, dt_du=np.array([2e-9, 5e-8, 1e-9, 3e-9]))
    eps_nuc, eps_nu = burning.heating(xmass, rho, temp)
    assert eps_nu[3] > eps_nuc[3]  # |eps_nuc - eps_nu| counts cooling too
    by_hand = [0.02 * t / (abs(en - ev) * c) for t, en, ev, c in zip(temp, eps_nuc, eps_nu, state.dt_du)]
    assert burning.timestep(xmass, rho, state) == pytest.approx(min(by_hand), rel=1e-15)
    # the hottest particles set the step: without them it is longer
    keep = [1, 3]
    sub = SimpleNamespace(temperature=temp[keep], dt_du=state.dt_du[keep])
    dt_sub = burning.timestep(xmass[keep], rho[keep], sub)
    assert dt_sub == pytest.approx(min(by_hand[k] for k in keep), rel=1e-15)
    assert dt_sub > burning.timestep(xmass, rho, state)
    # the heating itself: zone_rhs's eps_nuc (the same sum in another order: 1e-13 allows
    # its cancellation, measured <= 1e-15), and sneut5 at each particle's abar, zbar
    for i in range(len(rho)):
        ydot = zone_rhs(NET, rho[i], temp[i], xmass[i] / NET.a)[0]
        assert eps_nuc[i] == pytest.approx(energy_rate(NET, ydot), rel=1e-13)
    np.testing.assert_allclose(eps_nu, _eps_nu(burning, xmass, rho, temp), rtol=1e-15)


def test_particles_below_the_temperature_floor_do_not_burn():
    """min_temperature skips a particle colder than it at the step's start: its composition
    stays, its source, loss and derivatives are 0; the others burn exactly as without the
    floor (each particle's burn is its own).  What is skipped is negligible: at 5e7 K and
    2.6e9 g/cc eps_nuc = 3.6e-10 and eps_nu = 5.3e-3 erg/g/s."""
    x0 = np.array([X_CO, X_CO, X_ASH])
    rho, temp, dt = np.array([2.6e9, 2.6e9, 3e9]), np.array([5e7, 8e8, 1.2e9]), 1e-3
    floored = NuclearBurning(min_temperature=1e8)
    every = NuclearBurning(min_temperature=0.0)
    a = floored.step(floored.start(x0, rho, temp, dt), rho, temp)
    b = every.step(every.start(x0, rho, temp, dt), rho, temp)
    np.testing.assert_array_equal(a.xmass[0], x0[0])
    assert a.source[0] == a.ds_dt[0] == a.ds_drho[0] == a.e_nu[0] == 0.0
    for f in ("xmass", "source", "ds_dt", "ds_drho", "e_nu"):
        np.testing.assert_array_equal(getattr(a, f)[1:], getattr(b, f)[1:])
    # the skipped particle's burn without the floor: the losses' -eps_nu dt = -5.3e-6 erg/g
    # (at fixed rho, T the burn's source is (eps_nuc - eps_nu) dt to the burn's tolerance),
    # ~1e-19 of its u (~5e13 erg/g of ion heat alone at 5e7 K)
    eps_nuc, eps_nu = every.heating(x0[:1], rho[:1], temp[:1])
    assert eps_nuc[0] < 1e-9 and eps_nu[0] < 1e-2
    assert b.source[0] == pytest.approx((eps_nuc[0] - eps_nu[0]) * dt, rel=1e-6)


def test_implicit_step_refused_only_for_the_burns_own_heat():
    """``burn_jump`` refuses a converged implicit step whose burn heated a particle by more
    than JUMP_FACTOR x max_dlnT in ln T, |S| (dT/du)_rho / T, and not one whose T changed by
    the flow alone (a cold envelope particle compressed by 5 %, no burn): judged on the T
    change itself, the n = 2000 ignition star's steps were held at ~3 dt_Courant."""
    from isfaa.integrators.implicit.attempt import JUMP_FACTOR, burn_jump
    burning = NuclearBurning(max_dlnT=0.005)
    temp = np.array([7e8, 1e7])
    dt_du = np.array([2e-9, 1e-6])
    eos_end = SimpleNamespace(temperature=temp, dt_du=dt_du)
    limit = JUMP_FACTOR * burning.max_dlnT * temp[0] / dt_du[0]  # the heat (erg/g) at the limit
    quiet = SimpleNamespace(source=np.array([0.99 * limit, 0.0]))
    hot = SimpleNamespace(source=np.array([1.01 * limit, 0.0]))
    cooled = SimpleNamespace(source=np.array([-1.01 * limit, 0.0]))  # losses count as heat of either sign
    assert burn_jump(burning, quiet, eos_end) == ""
    assert "heated ln T by 0.0101" in burn_jump(burning, hot, eos_end)
    assert burn_jump(burning, cooled, eos_end) != ""
