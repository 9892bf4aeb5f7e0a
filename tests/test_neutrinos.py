"""Thermal neutrino losses (isfaa/physics/burning/neutrinos.py) against pynucastro's sneut5.

Reference: pynucastro 3.2 ``pynucastro.neutrino_cooling.sneut5`` (Itoh et al. 1996 fits, a
port of Timmes' sneut5), which the module ports operation by operation.
"""
import numpy as np
import pytest
from pynucastro.neutrino_cooling import sneut5

from isfaa.physics.burning import neutrinos as nm
from isfaa.physics.burning.neutrinos import (T_MIN, _sneut5, neutrino_components, neutrino_loss,
                                             neutrino_losses)


def _mix(mass_fractions):
    """abar = 1 / sum X/A, zbar = abar sum X Z / A for {(Z, A): X}."""
    abar = 1.0 / sum(x / a for (z, a), x in mass_fractions.items())
    return abar, abar * sum(x * z / a for (z, a), x in mass_fractions.items())


COMPOSITIONS = {
    "C/O 50/50": _mix({(6, 12): 0.5, (8, 16): 0.5}),
    "He4": _mix({(2, 4): 1.0}),
    "O/Ne 60/40": _mix({(8, 16): 0.6, (10, 20): 0.4}),
}
RHO = np.logspace(2.0, 10.0, 9)
TEMP = np.logspace(np.log10(1.1e7), 10.0, 12)
R, T = (g.ravel() for g in np.meshgrid(RHO, TEMP, indexing="ij"))
PARTS = ("pair", "plasma", "photo", "brem", "reco")
PYNUCASTRO_NAMES = dict(pair="spair", plasma="splas", photo="sphot", brem="sbrem", reco="sreco")

# The port repeats pynucastro's operations in its order, so the only differences are the
# last-ulp ones of exp/log10/sin/cos (numpy's vs libm's) and of the complex-step evaluation
# (complex log10), propagated through at most a few steps with arguments of O(1..100):
# measured max 1.6e-15 (total), 1e-13 leaves ~50x for another libm/CPU.
RTOL_PYNUCASTRO = 1e-13


def _reference(abar, zbar):
    out = {k: np.empty(R.size) for k in ("total",) + PARTS}
    for i, (r, t) in enumerate(zip(R, T)):
        total, comps = sneut5(r, t, abar=abar, zbar=zbar, full_output=True)
        out["total"][i] = total
        for k in PARTS:
            out[k][i] = getattr(comps, PYNUCASTRO_NAMES[k])
    return out


def _rel_err(a, b):
    """|a - b| / |b|, 0 where both are 0 (e.g. photo clipped, recombination out of range)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where((a == 0) & (b == 0), 0.0, np.abs(a - b) / np.abs(b))


@pytest.mark.parametrize("name", COMPOSITIONS)
def test_total_and_components_match_pynucastro(name):
    abar, zbar = COMPOSITIONS[name]
    ref = _reference(abar, zbar)
    snu, _, _ = neutrino_losses(R, T, abar, zbar)
    assert np.all(ref["total"] > 0)
    assert np.max(_rel_err(snu, ref["total"])) < RTOL_PYNUCASTRO
    parts = neutrino_components(R, T, abar, zbar)
    for k in PARTS:
        assert np.max(_rel_err(parts[k], ref[k])) < RTOL_PYNUCASTRO, k
    # every fit branch the grid should reach is reached (so the component test covers them):
    # photo T < 1e8, 1e8..1e9, > 1e9; both bremsstrahlung branches; pair T9 >= 10 at T = 1e10
    code = parts["code"]
    assert np.any(code & nm.BR_PHOT_LO) and np.any(code & nm.BR_PHOT_MID)
    assert np.any((code & (nm.BR_PHOT_LO | nm.BR_PHOT_MID)) == 0)
    assert np.any(code & nm.BR_BREM_WEAK) and np.any((code & nm.BR_BREM_WEAK) == 0)
    assert np.any((code & nm.BR_PAIR_T9) == 0)
    assert np.any(code & nm.BR_RECO_NEG) and np.any(code & nm.BR_RECO_POS)


# Central differences with relative step 1e-6: truncation ~ h^2 (d ln f / d ln x)^2 / 6 <=
# 2e-7 for the steepest term (pair, exp(-2/x_l) with 2/x_l <~ 700 where it is not 0),
# round-off ~ 1e-15 f / (h x) = 1e-9 f / x.  So the error is measured against
# max(|f'|, f / x): where f hardly depends on x (the per-gram total, whose d ln f / d ln rho
# falls to ~1e-4 where photo, ~ rho^0 per gram, dominates) a pure relative test would only
# measure the round-off of the difference quotient.
H_FD = 1e-6
RTOL_FD = 1e-6


def _same_branches(rho, temp, abar, zbar, axis):
    """True where x(1 - h), x, x(1 + h) take the same fit branches (branch codes equal), so
    the difference does not straddle a switch (several fits jump there, e.g. pair at T9 = 10
    on the grid's last temperature)."""
    codes = []
    for s in (-1.0, 0.0, 1.0):
        r, t = (rho * (1 + s * H_FD), temp) if axis == "rho" else (rho, temp * (1 + s * H_FD))
        codes.append(neutrino_components(r, t, abar, zbar)["code"])
    return (codes[0] == codes[1]) & (codes[1] == codes[2])


def _fd(f, rho, temp, abar, zbar, axis):
    """Central difference of f(rho, temp, abar, zbar) in ``axis`` with relative step H_FD."""
    if axis == "rho":
        up, down, dx = f(rho * (1 + H_FD), temp, abar, zbar), f(rho * (1 - H_FD), temp, abar, zbar), rho
    else:
        up, down, dx = f(rho, temp * (1 + H_FD), abar, zbar), f(rho, temp * (1 - H_FD), abar, zbar), temp
    return (up - down) / (2 * H_FD * dx)


@pytest.mark.parametrize("name", COMPOSITIONS)
@pytest.mark.parametrize("axis", ["temp", "rho"])
def test_derivatives_match_finite_differences(name, axis):
    abar, zbar = COMPOSITIONS[name]
    snu, dsdt, dsdr = neutrino_losses(R, T, abar, zbar)
    exact, x = (dsdr, R) if axis == "rho" else (dsdt, T)
    ok = _same_branches(R, T, abar, zbar, axis)
    assert ok.sum() >= 0.85 * ok.size  # the switches exclude only a few grid points
    fd = _fd(lambda *a: neutrino_losses(*a)[0], R, T, abar, zbar, axis)
    err = np.abs(exact - fd) / np.maximum(np.abs(exact), snu / x)
    assert np.max(err[ok]) < RTOL_FD
    if axis == "temp":   # the T9 = 10 jump of the pair fit: the straddling difference is far off
        assert not ok[T == 1e10].any() and np.max(err[T == 1e10]) > 1.0


def _complex_step_parts(rho, temp, abar, zbar, axis):
    """d(part)/dx of each of the five parts by the module's own complex step of ``_sneut5``."""
    out = np.empty((len(PARTS), rho.size))
    for i in range(rho.size):
        h = 1e-20 * (rho[i] if axis == "rho" else temp[i])
        r, t = (rho[i] + 1j * h, temp[i]) if axis == "rho" else (rho[i], temp[i] + 1j * h)
        out[:, i] = np.array(_sneut5(r, t, abar, zbar)[:5]).imag / h
    return out


@pytest.mark.parametrize("axis", ["temp", "rho"])
def test_component_derivatives_match_finite_differences(axis):
    """Each part's derivative on its own (a non-analytic step, e.g. a min/abs of a complex
    number, in a small part would not show in the total).  Same error measure as above."""
    abar, zbar = COMPOSITIONS["C/O 50/50"]
    ok = _same_branches(R, T, abar, zbar, axis)
    x = R if axis == "rho" else T
    exact = _complex_step_parts(R, T, abar, zbar, axis)
    for j, k in enumerate(PARTS):
        val = neutrino_components(R, T, abar, zbar)[k]
        fd = _fd(lambda *a: neutrino_components(*a)[k], R, T, abar, zbar, axis)
        # parts below 1e-250 erg/g/s (pair at T < 2e7, plasma at high density) lose their
        # derivative to underflow of the complex step's imaginary part (~1e-20 f): immaterial
        # to the total, excluded here
        # (recombination is 0 for nu > 10, half the grid; every part keeps >= 51 of 108 points)
        use = ok & (val > 1e-250)
        assert use.sum() >= 45, k
        with np.errstate(invalid="ignore"):   # 0/0 where a part is 0 (excluded by ``use``)
            err = np.abs(exact[j] - fd) / np.maximum(np.abs(exact[j]), val / x)
        assert np.max(err[use]) < RTOL_FD, k


def test_zero_below_cutoff():
    abar, zbar = COMPOSITIONS["C/O 50/50"]
    for r in (1e2, 1e6, 1e10):
        for t in (1e6, 9.99e6, np.nextafter(T_MIN, 0.0)):
            assert sneut5(r, t, abar=abar, zbar=zbar) == 0.0  # the reference's own cut-off
            assert neutrino_loss(r, t, abar, zbar) == (0.0, 0.0, 0.0)
    assert neutrino_loss(1e6, T_MIN, abar, zbar)[0] > 0.0  # the cut-off is T < 1e7, as sneut5


def test_array_wrapper_equals_scalar_calls():
    rng = np.random.default_rng(3)
    n = 200
    rho = 10.0 ** rng.uniform(2.0, 10.0, n)
    temp = 10.0 ** rng.uniform(6.5, 10.0, n)   # ~1/7 below the cut-off
    abar = rng.uniform(4.0, 20.0, n)
    zbar = abar * rng.uniform(0.45, 0.5, n)
    arrays = neutrino_losses(rho, temp, abar, zbar)
    scalars = np.array([neutrino_loss(*a) for a in zip(rho, temp, abar, zbar)]).T
    np.testing.assert_array_equal(np.array(arrays), scalars)   # same compiled code: bitwise
    assert np.any(temp < T_MIN) and np.all(arrays[0][temp < T_MIN] == 0.0)
    # scalar composition broadcast against arrays
    a, z = COMPOSITIONS["He4"]
    arrays = neutrino_losses(rho, temp, a, z)
    scalars = np.array([neutrino_loss(r, t, a, z) for r, t in zip(rho, temp)]).T
    np.testing.assert_array_equal(np.array(arrays), scalars)
    # the parts' sum is the total (the total's value is the complex step's real part; a
    # different path only through complex log10, so equal to round-off)
    parts = neutrino_components(rho, temp, a, z)
    np.testing.assert_allclose(sum(parts[k] for k in PARTS), arrays[0], rtol=1e-14, atol=0.0)
