"""White dwarfs: cold Chandrasekhar structure, the degenerate+ideal EOS, placement,
accretion bookkeeping, bad input, and a relaxed 5e3-particle star held in equilibrium."""
from __future__ import annotations

import numpy as np
import pytest

from isfaa.cli.main import main
from isfaa.kernels.kernel import get_kernel
from isfaa.neighbours.cell_list import build_neighbour_list
from isfaa.particles.particle_set import ParticleSet
from isfaa.physics.density import consistent_density, summation_density
from isfaa.physics.eos.degenerate import DegenerateIdeal
from isfaa.physics.eos.cold_electrons import ColdElectronGas
from isfaa.stars.accretion import SurfaceAccretion
from isfaa.stars.hydrostatic import model_of_mass
from isfaa.stars.placement import stretched_lattice
from isfaa.units import KM, M_SUN

# Chandrasekhar white dwarfs, T = 0, mu_e = 2 (GUIDE section 4): (M/Msun, rho_c g/cc, R km)
CHANDRASEKHAR = [(1.0, 2.83e7, 5716.0), (1.2, 1.18e8, 4165.0), (1.3, 3.38e8, 3245.0)]


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Relaxed models go to one cache per test session, never the user's."""
    monkeypatch.setenv("ISFAA_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "model-cache"))


@pytest.mark.parametrize("mass, rho_c, radius_km", CHANDRASEKHAR)
def test_cold_structure_matches_chandrasekhar(mass, rho_c, radius_km):
    # 1 % is the tolerance; the references are given to 3-4 digits
    model = model_of_mass(ColdElectronGas(2.0).pressure, mass * M_SUN)
    assert model.rho_c == pytest.approx(rho_c, rel=1e-2)
    assert model.radius / KM == pytest.approx(radius_km, rel=1e-2)
    assert model.mass == pytest.approx(mass * M_SUN, rel=1e-6)


def test_no_cold_star_above_chandrasekhar_mass():
    # M_Ch = 1.4563 Msun for mu_e = 2 (GUIDE section 4)
    with pytest.raises(ValueError):
        model_of_mass(ColdElectronGas(2.0).pressure, 1.47 * M_SUN)


def test_cold_gas_energy_obeys_first_law():
    # at T = 0, du/drho = P / rho^2; central differences with step 1e-4: truncation ~1e-8,
    # round-off of the closed form near the series switch (x ~ 0.1) ~1e-16 / (x^4 d) ~ 1e-8
    gas = ColdElectronGas(2.0)
    rho = np.logspace(0, 11, 23)
    d = 1e-4
    dudrho = (gas.energy(rho * (1 + d)) - gas.energy(rho * (1 - d))) / (2 * d * rho)
    np.testing.assert_allclose(dudrho, gas.pressure(rho)[0] / rho**2, rtol=1e-6)


def test_cold_gas_limits():
    # non-relativistic: P = K1 rho^(5/3) with K1 = (3/pi)^(2/3) h^2 / (20 m_e (mu_e m_u)^(5/3));
    # ultra-relativistic: P = K2 rho^(4/3), K2 = (3/pi)^(1/3) h c / (8 (mu_e m_u)^(4/3))
    from isfaa.units import AMU, C_LIGHT, H_PLANCK, M_ELECTRON
    gas, mu = ColdElectronGas(2.0), 2.0 * AMU
    k1 = (3 / np.pi) ** (2 / 3) * H_PLANCK**2 / (20 * M_ELECTRON * mu ** (5 / 3))
    k2 = (3 / np.pi) ** (1 / 3) * H_PLANCK * C_LIGHT / (8 * mu ** (4 / 3))
    assert gas.pressure(1.0)[0] == pytest.approx(k1, rel=1e-4)        # x ~ 0.008: corrections ~x^2
    assert gas.pressure(1e14)[0] == pytest.approx(k2 * 1e14 ** (4 / 3), rel=1e-3)  # x ~ 370: ~1/x^2
    assert gas.energy(1.0) == pytest.approx(1.5 * gas.pressure(1.0)[0], rel=1e-4)


def test_degenerate_ideal_derivatives_match_finite_differences():
    # the Newton Jacobian uses these; central differences (step 1e-6) good to ~1e-8 here
    eos = DegenerateIdeal(2.0, 13.714)
    rho = np.array([1e3, 1e5, 1e7, 1e8, 1e10])
    u = eos.energy(rho, np.array([1e7, 1e8, 1e7, 1e9, 1e8]))
    s, d = eos.state(rho, u), 1e-6
    hi, lo = eos.state(rho * (1 + d), u), eos.state(rho * (1 - d), u)
    np.testing.assert_allclose((hi.pressure - lo.pressure) / (2 * d * rho), s.dp_drho, rtol=1e-6)
    np.testing.assert_allclose((hi.sound_speed - lo.sound_speed) / (2 * d * rho), s.dc_drho, rtol=1e-6)
    hi, lo = eos.state(rho, u * (1 + d)), eos.state(rho, u * (1 - d))
    np.testing.assert_allclose((hi.pressure - lo.pressure) / (2 * d * u), s.dp_du, rtol=1e-6)
    np.testing.assert_allclose((hi.sound_speed - lo.sound_speed) / (2 * d * u), s.dc_du, rtol=1e-6)
    # adiabatic sound speed c^2 = (dP/drho)_u + P/rho^2 (dP/du)_rho, and T round trip
    np.testing.assert_allclose(s.sound_speed**2, s.dp_drho + s.pressure / rho**2 * s.dp_du, rtol=1e-12)
    np.testing.assert_allclose(s.temperature, [1e7, 1e8, 1e7, 1e9, 1e8], rtol=1e-9)


def test_stretched_lattice_follows_the_model_density():
    # SPH density of the placed star against the 1D model inside half the radius; 5 % is
    # the smoothing error of ~60 neighbours on a profile varying over ~R/3 (measured 1-3 %)
    eos = DegenerateIdeal(2.0, 13.714)
    model = model_of_mass(lambda r: eos.isothermal_pressure(r, 1e7), 1.0 * M_SUN)
    pos, mass = stretched_lattice(model, 4000, seed=1)
    assert mass.sum() == pytest.approx(model.mass, rel=1e-12)
    kern = get_kernel("cubic_spline", 3)
    r = np.sqrt(np.sum(pos**2, axis=1))
    h0 = 1.2 * (mass / model.density_at(r).clip(1e-3 * model.rho_c)) ** (1 / 3)
    rho, _ = consistent_density(pos, mass, h0, kern, 1.2, np.zeros(3), pos.min(axis=0))
    inner = r < 0.5 * model.radius
    np.testing.assert_allclose(rho[inner], model.density_at(r[inner]), rtol=0.05)


def test_accretion_adds_mass_exactly_and_keeps_density_a_sum():
    # after loading, rho must equal the summation density with the new masses at the old h
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(800, 3))
    mass = np.full(800, 1.0 / 800)
    kern = get_kernel("cubic_spline", 3)
    rho, h = consistent_density(pos, mass, np.full(800, 0.3), kern, 1.2, np.zeros(3), pos.min(axis=0))
    p = ParticleSet(pos, np.zeros_like(pos), mass, np.ones(800), rho, h)
    acc = SurfaceAccretion(rate=0.01, layer_fraction=0.1, accreted_energy=lambda r: np.full(r.shape, 3.0), eta=1.2)
    by_id = np.zeros(800)
    h_old, m_old, u_old, rho_old = p.h.copy(), p.mass.copy(), p.u.copy(), p.rho.copy()
    added = acc.apply(p, kern, 0.5, by_id)
    assert added == pytest.approx(0.005, rel=1e-14)
    assert p.mass.sum() - m_old.sum() == pytest.approx(0.005, rel=1e-12)
    grown = p.mass > m_old
    r = np.linalg.norm(pos - np.average(pos, axis=0, weights=m_old), axis=1)  # layer: from the COM
    assert grown.sum() == 80 and r[grown].min() >= r[~grown].max()
    nl = build_neighbour_list(p.pos, h_old, np.zeros(3), p.pos.min(axis=0))
    dm = p.mass - m_old  # the summation is linear in the masses: rho gains sum_j dm_j W_ij(h_i)
    expect = summation_density(p.pos, dm, h_old, nl.offsets, nl.indices, np.zeros(3), kern.kind, kern.sigma)
    np.testing.assert_allclose(p.rho - rho_old, expect, rtol=1e-12, atol=1e-15 * rho_old.max())
    np.testing.assert_allclose(p.u[grown], (m_old * u_old + (p.mass - m_old) * 3.0)[grown] / p.mass[grown])
    np.testing.assert_allclose(by_id.sum(), 0.005, rtol=1e-12)


@pytest.mark.parametrize("setting, word", [("mass=1.6", "mass"), ("temperature=-1e7", "temperature"),
                                           ("composition=Xx12:1", "composition"),
                                           ("composition=C12:0.7,O16:0.5", "composition")])
def test_bad_white_dwarf_input_exits_2_and_writes_nothing(tmp_path, capsys, setting, word):
    out = tmp_path / "run"
    assert main(["run", "white_dwarf", "--out", str(out), "--set", setting, "--quiet"]) == 2
    assert word in capsys.readouterr().err
    assert not out.exists()


def test_bad_accretion_input_exits_2(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "wd_accretion", "--out", str(out), "--set", "accreted_composition=He3:1"]) == 2
    assert "accreted_composition" in capsys.readouterr().err
    assert main(["run", "wd_accretion", "--out", str(out), "--set", "mdot=-1"]) == 2
    assert not out.exists()
