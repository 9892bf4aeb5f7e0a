"""Stellar EOS (ions + e-/e+ Fermi gas via a Helmholtz table + radiation): composition
parsing, accuracy vs pynucastro, physical limits, thermodynamic consistency, derivatives
vs finite differences, the (rho, u) -> T inversion."""
from __future__ import annotations

import numpy as np
import pytest

from isfaa.physics.eos import Composition, EOSState, StellarEOS, composition_from_spec
from isfaa.physics.eos.stellar.fermi import pair_gas_exact
from isfaa.scenes.solutions.chandrasekhar import ColdElectronGas
from isfaa.units import A_RADIATION, AMU, K_BOLTZMANN

CO = "C12:0.5,O16:0.5"
RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def eos():
    return StellarEOS(composition_from_spec(CO))  # table from the disk cache (built once)


@pytest.fixture(scope="module")
def eos_norad():
    return StellarEOS(composition_from_spec(CO), radiation=False)


def rel(a, b):
    return np.abs(np.asarray(a) / np.asarray(b) - 1.0)


def central(f, x, h=1e-6):
    dx = h * x
    return (f(x + dx) - f(x - dx)) / (2.0 * dx)


# -- composition ---------------------------------------------------------------------
def test_composition_values():
    c = composition_from_spec("c12:0.5, O16:0.5")
    # 1/abar = 0.5/12 + 0.5/16 = 7/96 exactly; ye = 0.5 (Z = A/2 for both)
    assert c.abar == pytest.approx(96.0 / 7.0, rel=1e-15)
    assert c.ye == pytest.approx(0.5, rel=1e-15)
    assert c.zbar == pytest.approx(48.0 / 7.0, rel=1e-15)
    assert c.mu_e == pytest.approx(2.0, rel=1e-15) and c.mu_ion == c.abar
    assert dict(c.mass_fractions) == {"C12": 0.5, "O16": 0.5}
    he = composition_from_spec("He4:1")
    assert (he.abar, he.ye) == (4.0, 0.5)
    h = Composition({"H1": 0.7, "He4": 0.3})  # ye = 0.7 + 0.3/2
    assert h.ye == pytest.approx(0.85, rel=1e-15)
    assert composition_from_spec(h.spec()) == h


@pytest.mark.parametrize("spec,match", [
    ("C13:1", "unknown nuclide 'C13'; known nuclides: H1, He4, C12"),
    ("C12:0.5,O16:0.4", "sum to 1 within 1e-06"),
    ("C12:1.5,O16:-0.5", "must be a finite number > 0"),
    ("C12:0,O16:1", "must be a finite number > 0"),
    ("C12=0.5,O16:0.5", "expected NAME:FRACTION"),
    ("C12:half,O16:0.5", "is not a number"),
    ("C12:0.5,c12:0.5", "given twice"),
    ("", "non-empty string"),
])
def test_composition_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        composition_from_spec(spec)


def test_composition_sum_tolerance():
    composition_from_spec("C12:0.5000004,O16:0.5")  # off by 4e-7 < 1e-6: accepted
    with pytest.raises(ValueError, match="sum to 1"):
        composition_from_spec("C12:0.500002,O16:0.5")


def test_coulomb_not_implemented():
    with pytest.raises(NotImplementedError, match="coulomb"):
        StellarEOS(composition_from_spec(CO), coulomb=True)


# -- accuracy vs pynucastro ------------------------------------------------------------
def _pynucastro_grid(n_rho=10, n_t=10):
    pyna = pytest.importorskip("pynucastro", reason="pynucastro (test extra) not installed: "
                               "skipping the comparison with its StellarEOS")
    from pynucastro.eos import StellarEOS as PynaEOS

    comp = pyna.Composition([pyna.Nucleus("c12"), pyna.Nucleus("o16")])
    comp.set_equal()
    ref = PynaEOS()
    rho = np.geomspace(1.0, 1e10, n_rho)
    temp = np.geomspace(1e4, 1e10, n_t)
    rr, tt = np.meshgrid(rho, temp, indexing="ij")
    out = np.array([[vars(ref.pe_state(r, t, comp))[k] for k in ("p", "e", "dp_drho", "dp_dT",
                                                                    "de_dT", "gamma1")]
                    for r, t in zip(rr.ravel(), tt.ravel())])
    return rr.ravel(), tt.ravel(), out


@pytest.mark.slow
def test_matches_pynucastro(eos):
    """100 states, rho in [1, 1e10] g/cc, T in [1e4, 1e10] K, 50/50 C/O (~5 s in pynucastro)."""
    rho, temp, ref = _pynucastro_grid()
    s = eos.thermo(rho, temp)
    # target 1e-4 (task); measured max ~2e-6 (P) and ~5e-6 (u), set by the table spacing
    # and pynucastro's own quadrature (the two agree at table nodes to ~2e-9, CODATA 2022
    # vs 2018 constants)
    assert rel(s.pressure, ref[:, 0]).max() < 1e-4
    assert rel(s.energy, ref[:, 1]).max() < 1e-4
    # derivatives: 1e-3 (interpolant derivatives, one order less accurate than values)
    assert rel(s.dp_drho, ref[:, 2]).max() < 1e-3
    assert rel(s.dp_dT, ref[:, 3]).max() < 1e-3
    assert rel(s.du_dT, ref[:, 4]).max() < 1e-3
    assert rel(s.gamma1, ref[:, 5]).max() < 1e-3
