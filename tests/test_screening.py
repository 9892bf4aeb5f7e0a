"""Plasma screening (isfaa/physics/burning/screening.py): ln f against pynucastro 3.2's own
functions, the analytic derivatives against finite differences, the weak-screening limits,
and the C12+C12 check numbers of Chugunov et al. 2007 at white-dwarf density."""
from __future__ import annotations

import numpy as np
import pytest
from pynucastro.screening import PlasmaState, ScreenFactors
from pynucastro.screening import chugunov_2007 as pyna_chugunov_2007
from pynucastro.screening import screen5 as pyna_screen5

from isfaa.physics.burning.screening import (
    CHUGUNOV_2007, SCREEN5, SCREENING, chugunov_2007, electron_density, plasma_moments,
    screen5, screen_pair, screening_code)

# (Z1, A1, Z2, A2): C12+C12, C12+O16, O16+O16, He4+He4, He4+Be8, He4+C12, p+Na23
PAIRS = [(6, 12, 6, 12), (6, 12, 8, 16), (8, 16, 8, 16), (2, 4, 2, 4), (2, 4, 4, 8),
         (2, 4, 6, 12), (1, 1, 11, 23)]
# mass fractions: C/O 50/50, and a carbon-burning mixture with p and He4
COMPOSITIONS = {
    "CO": {(6, 12): 0.5, (8, 16): 0.5},
    "burning": {(6, 12): 0.3, (8, 16): 0.3, (10, 20): 0.15, (11, 23): 0.05, (12, 24): 0.1,
                (1, 1): 0.05, (2, 4): 0.05},
}
RHOS = np.logspace(4.0, 10.0, 13)
TEMPS = np.logspace(7.0, np.log10(3e9), 13)


def _composition(name):
    za = np.array(list(COMPOSITIONS[name]), dtype=float)
    x = np.array(list(COMPOSITIONS[name].values()))
    return za[:, 0], x / za[:, 1]  # Z, Y = X / A


def _ours(method, temp, rho, moments, pair):
    abar, zbar, z2bar, ytot, _ = moments
    z1, a1, z2, a2 = map(float, pair)
    if method == "chugunov_2007":
        return chugunov_2007(temp, electron_density(rho, abar, zbar), z1, a1, z2, a2)
    return screen5(temp, rho, zbar, z2bar, ytot, z1, a1, z2, a2)


@pytest.mark.parametrize("comp", list(COMPOSITIONS))
def test_moments_match_pynucastro_plasma_state(comp):
    Z, Y = _composition(comp)
    abar, zbar, z2bar, ytot, ye = plasma_moments(Y, Z)
    st = PlasmaState(1e8, 1e7, Y, Z)
    # same numba reductions in the same order: equal to round-off
    np.testing.assert_allclose([abar, zbar, z2bar], [st.abar, st.zbar, st.z2bar], rtol=1e-15)
    np.testing.assert_allclose(electron_density(1e7, abar, zbar), st.n_e, rtol=1e-15)
    assert ye == pytest.approx(zbar / abar, rel=1e-15)
    assert ytot == pytest.approx(1 / st.abar, rel=1e-15)


@pytest.mark.parametrize("comp", list(COMPOSITIONS))
@pytest.mark.parametrize("method", SCREENING)
def test_ln_f_matches_pynucastro(method, comp):
    """Same expressions and constants as pynucastro 3.2 (which returns ln f): measured
    identical for chugunov_2007, <= 3e-15 relative for screen5 (its Itoh/Graboske
    prefactors are formed once by numpy here, per call by numba there); 1e-12 leaves room
    for a libm's last bit only."""
    pyna = {"chugunov_2007": pyna_chugunov_2007, "screen5": pyna_screen5}[method]
    Z, Y = _composition(comp)
    moments = plasma_moments(Y, Z)
    values = []
    for rho in RHOS:
        for temp in TEMPS:
            st = PlasmaState(temp, rho, Y, Z)
            for pair in PAIRS:
                ref = pyna(st, ScreenFactors(*pair))
                got = _ours(method, temp, rho, moments, pair)[0]
                assert got == pytest.approx(ref, rel=1e-12, abs=0.0), (rho, temp, pair)
                values.append(ref)
    # the grid spans weak screening (ln f ~ 5e-4) to strong (ln f ~ 270-340); the final
    # max(ln f, 0) never clips for these pairs (nor on 2e5 random points, Z <= 28,
    # rho 1e-6..1e12, T 1e5..3e10, measured)
    assert min(values) < 1e-3 and max(values) > 250


def _check_derivative(exact, f, x, stats, h=1e-6):
    """Compare ``exact`` with the central difference of f at x (relative step h), unless a
    kink (a clip or regime edge) lies in the stencil: there the one-sided differences
    disagree by more than curvature explains (their difference D(h) = [f(x+h) - 2 f(x) +
    f(x-h)] / h is ~h f'' where f is smooth, so D(h) = 2 D(h/2)), or the central
    differences with steps h and h/2 disagree (they agree to ~h^2 f''' where smooth).
    Such points are counted as skipped; every other point must agree to 1e-6."""
    dx = h * x
    fp, fq, f0, fr, fm = f(x + dx), f(x + dx / 2), f(x), f(x - dx / 2), f(x - dx)
    cd, cd2 = (fp - fm) / (2 * dx), (fq - fr) / dx
    d1, d2 = (fp - 2 * f0 + fm) / dx, (fq - 2 * f0 + fr) / (dx / 2)
    # round-off of these differences: ~1e-16 |f| / (1e-6 x) each; a floor of 1e-8 |f|/x
    floor = 1e-8 * abs(f0) / x
    kink_tol = 1e-7 * abs(cd) + floor
    if abs(cd - cd2) > kink_tol or abs(d1 - 2 * d2) > kink_tol:
        stats["skipped"] += 1
        return
    stats["checked"] += 1
    # central difference truncation ~1e-12 relative: 1e-6 is the brief's tolerance
    assert abs(exact - cd) <= 1e-6 * abs(cd) + floor, (exact, cd, x)


@pytest.mark.parametrize("comp", list(COMPOSITIONS))
@pytest.mark.parametrize("method", SCREENING)
def test_derivatives_against_finite_differences(method, comp):
    Z, Y = _composition(comp)
    abar, zbar, _, _, _ = moments = plasma_moments(Y, Z)
    stats = {"checked": 0, "skipped": 0}
    for rho in RHOS[::2]:
        for temp in TEMPS[::2]:
            for pair in PAIRS:
                _, d_t, d_2 = _ours(method, temp, rho, moments, pair)
                _check_derivative(
                    d_t, lambda t: _ours(method, t, rho, moments, pair)[0], temp, stats)
                if method == "chugunov_2007":  # second derivative: d/dn_e at fixed T
                    z1, a1, z2, a2 = map(float, pair)
                    _check_derivative(
                        d_2, lambda n: chugunov_2007(temp, n, z1, a1, z2, a2)[0],
                        electron_density(rho, abar, zbar), stats)
                else:
                    _check_derivative(
                        d_2, lambda r: _ours(method, temp, r, moments, pair)[0], rho, stats)
    # a 2e-6-wide stencil rarely meets a branch edge (measured: none of 686 here; the
    # edges themselves are tested below)
    assert stats["skipped"] <= 0.02 * (stats["checked"] + stats["skipped"]), stats


def _screen5_regime(temp, rho, Y, Z, pair):
    """screen5's branch from pynucastro's own plasma factors: 'weak' (Gamma_eff <= 0.3),
    'intermediate' (<= 0.8), 'strong', or 'capped' (3 Gamma/tau > 1.6)."""
    st, scn = PlasmaState(temp, rho, Y, Z), ScreenFactors(*pair)
    gamef = np.cbrt(2) * pair[0] * pair[2] / scn.zs13 * st.aa
    if gamef / (st.taufac * scn.aznut) > 1.6:
        return "capped"
    return "weak" if gamef <= 0.3 else "intermediate" if gamef <= 0.8 else "strong"


def test_derivatives_across_screen5_regimes():
    """A fine temperature scan through screen5's weak / intermediate / strong regimes and
    its 3 Gamma/tau = 1.6 cap: every branch is visited and its derivatives checked."""
    Z, Y = _composition("CO")
    moments = plasma_moments(Y, Z)
    stats = {"checked": 0, "skipped": 0}
    checked = {}
    for rho in (1e4, 1e8):
        for temp in np.logspace(6.5, 9.5, 120):
            for pair in ((6, 12, 6, 12), (1, 1, 11, 23)):
                _, d_t, d_r = _ours("screen5", temp, rho, moments, pair)
                before = stats["checked"]
                _check_derivative(
                    d_t, lambda t: _ours("screen5", t, rho, moments, pair)[0], temp, stats)
                _check_derivative(
                    d_r, lambda r: _ours("screen5", temp, r, moments, pair)[0], rho, stats)
                regime = _screen5_regime(temp, rho, Y, Z, pair)
                checked[regime] = checked.get(regime, 0) + stats["checked"] - before
    regimes = ("weak", "intermediate", "strong", "capped")
    assert min(checked.get(r, 0) for r in regimes) >= 10, checked
    # only stencils within 1e-6 T or rho of a branch edge are skipped (measured: none of 960)
    assert stats["skipped"] <= 4, stats


def test_screen5_kinks_are_detected_and_one_sided_derivatives_hold():
    """At screen5's branch edges (C12+C12, C/O): Gamma_eff = 0.3 and 0.8 (rho = 1e4 g/cc),
    the quantum factor's floor 1 - 0.0562 alpha^3 = 0.77 and the cap alpha = 3 Gamma/tau =
    1.6 (rho = 1e8 g/cc), located from pynucastro's own plasma factors.  A stencil across
    an edge is skipped by ``_check_derivative``, and 3e-7 T to either side the analytic
    derivative is that side's one-sided difference (whose own error is ~h T f''/f' <~
    1e-5 here: tolerance 1e-4)."""
    Z, Y = _composition("CO")
    moments = plasma_moments(Y, Z)
    pair = (6, 12, 6, 12)
    scn = ScreenFactors(*pair)
    t0 = 1e8
    edges = []
    for rho in (1e4, 1e8):
        st = PlasmaState(t0, rho, Y, Z)
        gamef0 = np.cbrt(2) * 36 / scn.zs13 * st.aa                 # ~ 1/T
        alpha0 = gamef0 / (st.taufac * scn.aznut)                   # ~ T^-2/3
        if rho == 1e4:
            edges += [(rho, t0 * gamef0 / 0.3), (rho, t0 * gamef0 / 0.8)]
        else:
            alpha_q = np.cbrt(0.23 / 0.0562)                        # 1 - 0.0562 a^3 = 0.77
            edges += [(rho, t0 * (alpha0 / alpha_q)**1.5), (rho, t0 * (alpha0 / 1.6)**1.5)]
    for rho, t_edge in edges:
        def f(t):
            return screen5(t, rho, *moments[1:4], *map(float, pair))[0]
        stats = {"checked": 0, "skipped": 0}
        _check_derivative(0.0, f, t_edge, stats)
        assert stats == {"checked": 0, "skipped": 1}, (rho, t_edge)
        for side in (1, -1):
            t = t_edge * (1 + side * 3e-7)
            dt = 1e-6 * t
            one_sided = side * (f(t + side * dt) - f(t)) / dt
            d_t = screen5(t, rho, *moments[1:4], *map(float, pair))[1]
            assert d_t == pytest.approx(one_sided, rel=1e-4), (rho, t_edge, side)


def test_chugunov_derivatives_through_the_smooth_clips():
    """T/T_p through its half-cosine clip band 0.1..0.2 (C12+C12 at 1e10 g/cc) and Gamma
    through its cap band 590..600 (Mg24+Mg24 at 1e8 g/cc, T ~ 9e6 K): derivatives vs FD
    inside the bands, and below T = 0.1 T_p ln f is T-independent with d/dT = 0 exactly."""
    from pynucastro.constants import constants as c
    Z, Y = _composition("CO")
    abar, zbar, _, _, _ = plasma_moments(Y, Z)
    in_band = {"T_norm": 0, "Gamma": 0}
    stats = {"checked": 0, "skipped": 0}
    for rho, pair, temps in ((1e10, (6, 12, 6, 12), np.linspace(3.5e7, 8.5e7, 60)),
                             (1e8, (12, 24, 12, 24), np.linspace(8.7e6, 9.0e6, 60))):
        z1, a1, z2, a2 = map(float, pair)
        n_e = electron_density(rho, abar, zbar)
        zt = 0.5 * (np.cbrt(z1) + np.cbrt(z2))
        t_p = c.hbar / c.k * c.q_e * np.sqrt(4 * np.pi * z1 * z2 * n_e / zt**3
                                             / (2 * a1 * a2 / (a1 + a2) * c.m_u_C18))
        for temp in temps:
            before = stats["checked"]
            _, d_t, d_n = chugunov_2007(temp, n_e, z1, a1, z2, a2)
            _check_derivative(d_t, lambda t: chugunov_2007(t, n_e, z1, a1, z2, a2)[0],
                              temp, stats)
            _check_derivative(d_n, lambda n: chugunov_2007(temp, n, z1, a1, z2, a2)[0],
                              n_e, stats)
            gamma = (c.q_e**2 / c.k * np.cbrt(4 * np.pi * n_e / 3) * z1 * z2
                     / (zt * max(temp, 0.1 * t_p)))
            if stats["checked"] - before == 2:
                in_band["T_norm"] += 0.1 < temp / t_p < 0.2
                in_band["Gamma"] += 590 < gamma < 600
    assert min(in_band.values()) >= 10, in_band
    # smooth_clip is C1 (f'' jumps at the band edges): measured none of 240 skipped
    assert stats["skipped"] <= 4, stats
    # O16+O16 at 1e10 g/cc: T_p ~ 3.9e8 K, so 1e7 and 2e7 K are below 0.1 T_p
    n_e = electron_density(1e10, abar, zbar)
    a = chugunov_2007(1e7, n_e, 8.0, 16.0, 8.0, 16.0)
    b = chugunov_2007(2e7, n_e, 8.0, 16.0, 8.0, 16.0)
    assert a[0] == b[0] > 0 and a[1] == 0.0 and a[2] != 0.0


def test_weak_screening_limits_are_ln_f():
    """Independent of pynucastro: in weak screening ln f -> 0, not f -> 1.  screen5 is
    Graboske et al. 1973's ln f = Z1 Z2 0.188 sqrt(rho ytot (z2bar + zbar) / T6^3)
    exactly; chugunov_2007 tends to its Debye-Hueckel-like limit sqrt(3) Gamma^3/2
    (A1/sqrt(A2) + A3 = sqrt(3) in eq. 19), Gamma = e^2 (4 pi n_e/3)^1/3 Z1 Z2 / (zt k T)."""
    from isfaa.physics.burning.screening import K_B, Q_E
    Z, Y = _composition("CO")
    abar, zbar, z2bar, ytot, _ = plasma_moments(Y, Z)
    rho, temp = 1e-2, 3e9
    lnf = screen5(temp, rho, zbar, z2bar, ytot, 6.0, 12.0, 6.0, 12.0)[0]
    graboske = 36 * 0.188 * np.sqrt(rho * ytot * (z2bar + zbar) / (temp / 1e6)**3)
    assert lnf == pytest.approx(graboske, rel=1e-14)  # the same product, reordered
    # pynucastro 3.2 returns ln f too (older releases returned f = exp(h), ~1 here)
    ref = pyna_screen5(PlasmaState(temp, rho, Y, Z), ScreenFactors(6, 12, 6, 12))
    assert ref == pytest.approx(graboske, rel=1e-14)
    n_e = electron_density(rho, abar, zbar)
    gamma = Q_E**2 * np.cbrt(4 * np.pi * n_e / 3) * 36 / (np.cbrt(6.0) * K_B * temp)
    lnf = chugunov_2007(temp, n_e, 6.0, 12.0, 6.0, 12.0)[0]
    assert gamma < 3e-4 and lnf < 1e-5
    # the next terms of eq. 19 are relative O(Gamma) ~ 3e-4 and B1/B2 Gamma^1/2 / sqrt(3)
    # ~ 2.5e-4 (measured -3.0e-4 in all)
    assert lnf == pytest.approx(np.sqrt(3) * gamma**1.5, rel=1e-3)


def test_chugunov_check_numbers_and_screen5():
    """Chugunov et al. 2007 for C12+C12 at rho = 2.6e9 g/cc, X(C12) = X(O16) = 0.5, as
    implemented in pynucastro (the project's guide): ln f = 17.6, 8.9, 6.7 at T = 3e8,
    6e8, 8e8 K to the quoted 0.1 (measured 17.550, 8.927, 6.695).  screen5 at the same
    points, measured 17.595, 8.914, 6.683: within 0.05 of the quoted values (and of
    chugunov_2007: 0.045, 0.013, 0.011)."""
    Z, Y = _composition("CO")
    abar, zbar, z2bar, ytot, _ = plasma_moments(Y, Z)
    rho = 2.6e9
    n_e = electron_density(rho, abar, zbar)
    for temp, quoted in ((3e8, 17.6), (6e8, 8.9), (8e8, 6.7)):
        c07 = chugunov_2007(temp, n_e, 6.0, 12.0, 6.0, 12.0)[0]
        s5 = screen5(temp, rho, zbar, z2bar, ytot, 6.0, 12.0, 6.0, 12.0)[0]
        assert abs(c07 - quoted) <= 0.05, (temp, c07)  # quoted to one decimal
        assert abs(s5 - quoted) <= 0.05, (temp, s5)
        assert abs(s5 - c07) <= 0.05, (temp, s5, c07)


def test_constants_are_pynucastros():
    from pynucastro.constants import constants as c

    from isfaa.physics.burning import screening
    # copied digit for digit, so ln f agrees to round-off
    assert (screening.K_B, screening.HBAR, screening.Q_E, screening.M_U) == \
        (c.k, c.hbar, c.q_e, c.m_u_C18)


def test_dispatch_and_names():
    assert [screening_code(n) for n in SCREENING] == [CHUGUNOV_2007, SCREEN5]
    with pytest.raises(ValueError, match="chugunov_2007, screen5"):
        screening_code("screen6")
    Z, Y = _composition("burning")
    abar, zbar, z2bar, ytot, _ = moments = plasma_moments(Y, Z)
    rho, temp = 3e8, 7e8
    n_e = electron_density(rho, abar, zbar)
    lnf, d_t, d_n = chugunov_2007(temp, n_e, 6.0, 12.0, 8.0, 16.0)
    # d/drho = d/dn_e * n_e / rho at fixed composition
    assert screen_pair(CHUGUNOV_2007, temp, rho, abar, zbar, z2bar, ytot,
                       6.0, 12.0, 8.0, 16.0) == (lnf, d_t, d_n * n_e / rho)
    assert screen_pair(SCREEN5, temp, rho, abar, zbar, z2bar, ytot, 6.0, 12.0, 8.0, 16.0) \
        == _ours("screen5", temp, rho, moments, (6, 12, 8, 16))
    with pytest.raises(ValueError, match="unknown screening code"):
        screen_pair(7, temp, rho, abar, zbar, z2bar, ytot, 6.0, 12.0, 8.0, 16.0)
