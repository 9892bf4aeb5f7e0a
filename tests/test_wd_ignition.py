"""The igniting white dwarf: bad input, the star of a given rho_c, the hot core laid on the
cold star, and a few burning steps of both integrators with the energy books closed."""
from __future__ import annotations

import inspect

import numpy as np
import pytest

from isfaa.cli.main import main
from isfaa.params import resolve
from isfaa.physics.eos.stellar import StellarEOS, composition_from_spec
from isfaa.scenes import get_scene
from isfaa.particles.particle_set import ParticleSet
from isfaa.scenes import wd_ignition as wi
from isfaa.scenes.wd_ignition import MODEL_RHO_C_RANGE, scaled_model
from isfaa.scenes.white_dwarf import MODEL_DENSITY_RANGE, make_star_eos, star_spec
from isfaa.stars.hydrostatic import integrate_structure, model_of_mass, tabulated_law
from isfaa.units import AMU, G_NEWTON, K_BOLTZMANN, M_SUN

SCENE = get_scene("wd_ignition")
# the small unrelaxed star of the fast tests: near-Chandrasekhar stars of <= 1000 particles
# do not relax (module docstring), and these tests are about the core, not the equilibrium
SMALL = {"n": 500, "relax": False}


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """1D models and relaxed stars go to one cache per test session, never the user's."""
    monkeypatch.setenv("ISFAA_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "model-cache"))


def _build(**overrides):
    values = resolve(SCENE.params, [{**SMALL, **overrides}])
    SCENE.validate(values)
    return SCENE.build(values), values


@pytest.mark.parametrize("override, message", [
    ({"rho_c": "1e4"}, "outside the 1D models' range [100000, 1e+11]"),
    ({"rho_c": "3e11"}, "outside the 1D models' range [100000, 1e+11]"),
    ({"core_mass": "1.4"}, "below the star's mass 1.369"),
    ({"core_mass": "1e-5"}, "holds no particle"),
    ({"composition": "C13:0.5,O16:0.5"}, "C13"),
    ({"composition": "C12:0.5,O16:0.4"}, "sum to 1"),
    ({"temperature": "-1e7"}, "temperature"),
    ({"core_temperature": "0"}, "core_temperature"),
    ({"stop_temperature": "6e8"}, "stop_temperature"),
])
def test_bad_input_is_refused_with_exit_2_one_line_and_nothing_written(tmp_path, capsys, override, message):
    out = tmp_path / "run"
    args = ["run", "wd_ignition"] + [a for k, v in override.items() for a in ("--set", f"{k}={v}")]
    assert main(args + ["--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_the_rho_c_range_is_the_1d_models_bracket():
    assert MODEL_RHO_C_RANGE == inspect.signature(model_of_mass).parameters["rho_c_range"].default


def test_hot_core_on_the_star_of_the_given_central_density():
    setup, values = _build()
    spec, p = setup.data["spec"], setup.particles
    # the mass of the structure integrated from rho_c, found again by the white dwarf's root
    # find of rho_c on the mass (brentq to 1e-12 in log rho_c; the ODEs at rtol 1e-10)
    assert spec.model.rho_c == pytest.approx(2.6e9, rel=1e-8)
    assert 1.36 < setup.data["mass"] < 1.38  # near-Chandrasekhar: M_Ch(mu_e = 2) 1.456, less Coulomb's 2.5 %
    # the particles carry the re-solved model's mass: the same structure to the ODEs' rtol 1e-10
    np.testing.assert_allclose(p.mass.sum() / M_SUN, setup.data["mass"], rtol=1e-9)
    # the core: the lattice's innermost particles (it is laid out and numbered outward from
    # its own centre, the origin) up to core_mass, within one particle
    core = setup.data["core"]
    r = np.linalg.norm(p.pos, axis=1)
    envelope = np.setdiff1d(np.arange(p.n), core)
    assert r[core].max() <= r[envelope].min()
    core_mass = p.mass[core].sum() / M_SUN
    assert values["core_mass"] - p.mass[0] / M_SUN < core_mass <= values["core_mass"]
    # T from the EOS's inversion of u with the particles' own Y_e, abar: in the degenerate
    # interior T sets ~1e-5 of u, so round-off of u shows in T at ~1e-10, far below 1e-6
    temp = setup.physics.eos_state(p).temperature
    np.testing.assert_allclose(temp[core], values["core_temperature"], rtol=1e-6)
    np.testing.assert_allclose(temp[envelope], values["temperature"], rtol=1e-6)
    comp = composition_from_spec("C12:0.5,O16:0.5")
    np.testing.assert_allclose(p.xmass[:, [2, 3]], 0.5, rtol=0, atol=0)
    np.testing.assert_allclose(p.ye, comp.ye, rtol=1e-14)
    np.testing.assert_allclose(p.abar, comp.abar, rtol=1e-14)
    # the core's thermal pressure excess at the centre: at least the ions' ideal gas
    # rho k dT / (abar m_u), at most 1.5 x that (degenerate electrons add (pi^2/3) zbar kT/E_F
    # ~ 25 % of it at kT / E_F ~ 0.01; radiation a T^4 / 3 is < 1e-4 of it)
    rho = float(np.mean(p.rho[np.argsort(r)[:16]]))
    eos = StellarEOS(comp, coulomb=True)
    p_cold = float(eos.thermo(np.array([rho]), np.array([values["temperature"]])).pressure[0])
    ions = rho * K_BOLTZMANN * (values["core_temperature"] - values["temperature"]) / (comp.abar * AMU) / p_cold
    assert ions <= setup.data["core_pressure_excess"] <= 1.5 * ions
    assert 0.005 < setup.data["core_pressure_excess"] < 0.015


SUMMARY_KEYS = ("t_runaway", "runaway_radius", "runaway_density", "E_nuc", "E_nu", "energy_bookkeeping_error",
                "e_kin_max", "e_kin_max_over_e_grav", "rho_c_over_model", "t_runaway_onezone", "T_c_initial",
                "t_runaway_onezone_densest", "rho_max_initial", "gravity_deficit", "mass",
                "rho_c_initial", "core_pressure_excess", "core_particles", "model_mass")


# a 1e9 K core of 0.5 Msun: its one-zone runaway to 1.5e9 K takes 8.6 ms at 2.2e9 g/cc
# (pynucastro), so its released energy soon stands above the integrator's own error
HOT = {**SMALL, "core_temperature": 1e9, "core_mass": 0.5, "stop_temperature": 1.5e9}


def _run(tmp_path, **sets):
    from isfaa.run.runner import plan_run, run_simulation

    rec = run_simulation(plan_run("wd_ignition", [{**HOT, **sets}], tmp_path / "run", force=False), quiet=True)
    assert rec.meta["status"] == "finished", rec.meta["status_reason"]
    return rec.summary, rec.arrays()


@pytest.mark.parametrize("integrator", [
    {"integrator": "explicit"},
    # the direct preset: Newton to 1e-7, so the implicit step's energy error is the theta
    # method's, not a loose Newton tolerance's
    {"integrator": "implicit", "solver_preset": "direct", "newton_tol": 1e-7},
])
def test_a_few_burning_steps_keep_the_energy_books(tmp_path, integrator):
    s, series = _run(tmp_path, t_end=2e-3, snap_dt=2e-3, **integrator)
    assert 2 <= s["steps"] <= 10
    for key in SUMMARY_KEYS:
        assert key in s, key
    for key in ("e_kin", "e_int", "e_pot", "e_tot", "e_nuc", "e_nu"):
        assert np.all(np.isfinite(series[key])), key
    assert s["E_nuc"] > 0 and 0 < s["E_nu"] < 1e-6 * s["E_nuc"]  # sneut5 at 1e9 K: ~1e-9 of eps_nuc
    # E_tot - E_nuc + E_nu holds to the hydrodynamics' own energy error: the unrelaxed
    # lattice's particle-scale oscillations give the KDK an O(dt^2) error of 1.4e-6 |E_grav|
    # at its first (Courant-limited) step: measured 0.052 of the E_nuc of these 2 ms explicit,
    # 0.039 implicit (theta 1/2, the same order); 0.1 bounds both
    assert s["energy_bookkeeping_error"] < 0.1, s["energy_bookkeeping_error"]
    assert s["energy_drift_over_e_grav"] < 1e-5
    # the core heats; no runaway yet (2 ms of the 8.6 ms)
    assert series["T_max"][-1] > series["T_max"][0] and np.isnan(s["t_runaway"]) and np.isnan(s["runaway_radius"])
    assert s["T_c_initial"] == pytest.approx(1e9, rel=1e-6)
    # the lattice star's SPH density at the centre (the 500-particle star resolves the core
    # only a few smoothing lengths across) against the 1D model's
    assert 0.5 < s["rho_c_over_model"] < 1.0
    # the one-zone runaway from the star's central density (8.6 ms at 2.2e9 g/cc); 10 t_end
    # is past it
    assert 0.005 < s["t_runaway_onezone"] < 0.02
    # the densest core particle is denser than the central mean, so its one-zone runaway is sooner
    assert s["rho_max_initial"] >= s["rho_c_initial"]
    assert s["t_runaway_onezone_densest"] <= s["t_runaway_onezone"]


@pytest.mark.slow
def test_the_hot_core_runs_away_where_the_densest_hot_particle_is(tmp_path):
    s, series = _run(tmp_path, t_end=0.05, snap_dt=0.05)
    assert s["T_max_final"] >= 1.5e9 and np.isfinite(s["t_runaway"])
    # the hottest particle is the densest of the core (no conduction: each burns in place),
    # denser than the mean of the 16 central particles the one-zone reference starts from,
    # so it runs away first: measured 6.87 ms against 8.57 ms one-zone
    assert 0.6 < s["t_runaway"] / s["t_runaway_onezone"] < 1.0
    assert s["runaway_density"] >= s["rho_c_initial"]
    assert s["runaway_radius"] < 0.5 * s["model_radius"]
    # the runaway released 1.4e-4 |E_grav|: the closure, 2.4e-7 |E_grav| once the burn bounds
    # the step, and 1.4e-6 at the first step, is the KDK's O(dt^2) error (see above)
    assert s["energy_bookkeeping_error"] < 0.02, s["energy_bookkeeping_error"]


@pytest.mark.slow
def test_the_hot_core_is_relaxed_with_the_star_and_the_star_is_cached():
    # a 1.15 Msun star (rho_c 1e8): 500 particles (Wendland C2, the scene's kernel) relax in
    # 2 probes (~1 min); the star of the 1D model's mass (rho_c_match off: one relaxation).
    # (The cubic spline's 500-particle star with this 8e8 K core broke down after 17 t_dyn
    # of probes above 1e-4.)
    sets = {"n": 500, "relax": True, "rho_c": 1e8, "relax_tol": 1e-4, "core_temperature": 8e8,
            "rho_c_match": False}
    setup, values = _build(**sets)
    assert setup.data["relax"]["relaxed"] == 1.0 and setup.data["relax"]["from_cache"] == 0.0
    temp = setup.physics.eos_state(setup.particles).temperature
    core = setup.data["core"]
    envelope = np.setdiff1d(np.arange(setup.particles.n), core)
    np.testing.assert_allclose(temp[core], 8e8, rtol=1e-6)
    np.testing.assert_allclose(temp[envelope], 1e7, rtol=1e-6)
    # the cached relaxed star itself: its damped rounds reset every particle to its own T
    # (the core's ids at 8e8 K) and the state kept is a probe's start, so the relaxed star
    # holds exactly the temperatures asked (measured: 2e-13), in the equilibrium the probe tested
    star = SCENE.star_values(values)
    relaxed, info = SCENE.initial_particles(star, star_spec(star), None, None, wi.hot_core_key(star))
    assert info["from_cache"] == 1.0
    hot = relaxed.ids < wi.core_count(values["core_mass"] * M_SUN, relaxed.mass[0])
    t_relaxed = star_spec(star).eos.state(relaxed.rho, relaxed.u).temperature
    np.testing.assert_allclose(t_relaxed[hot], 8e8, rtol=1e-9)
    np.testing.assert_allclose(t_relaxed[~hot], 1e7, rtol=1e-9)
    again, _ = _build(**sets)
    assert again.data["relax"]["from_cache"] == 1.0
    np.testing.assert_array_equal(again.particles.pos, setup.particles.pos)
    np.testing.assert_array_equal(again.particles.u, setup.particles.u)


def test_the_scaled_model_is_the_hydrostatic_star_of_the_weaker_gravity():
    """scaled_model(model, eps) must be the structure integrated from the same rho_c with
    G (1 - eps): the homology r -> a r, m -> a^3 m, a = (1 - eps)^(-1/2)."""
    eos = make_star_eos("stellar", "C12:0.5,O16:0.5", coulomb=True)
    law = tabulated_law(lambda rho: eos.isothermal_pressure(rho, 1e7), *MODEL_DENSITY_RANGE)
    eps = 0.02
    scaled = scaled_model(integrate_structure(law, 2.6e9), eps)
    weak = integrate_structure(law, 2.6e9, g_const=G_NEWTON * (1.0 - eps))
    # both integrations run at rtol 1e-10; the surface event's location is found to ~1e-9
    assert scaled.mass == pytest.approx(weak.mass, rel=1e-7)
    assert scaled.radius == pytest.approx(weak.radius, rel=1e-6)
    half = 0.5 * weak.mass
    assert scaled.radius_of_mass(half) == pytest.approx(weak.radius_of_mass(half), rel=1e-6)


def test_the_matched_star_finds_the_deficit_of_a_star_that_behaves_as_weaker_gravity(monkeypatch):
    """A stand-in relaxation whose star stands where the 1D model of G (1 - 0.03) stands (as
    an SPH star does, with its own eps): from the first guess, one correction finds eps to
    within the 4 % match of rho_c, and the second relaxation is the matched one."""
    values = resolve(SCENE.params, [{"n": 2000}])
    star = SCENE.star_values(values)
    spec = star_spec(star)
    eps_true = 0.03
    calls = []

    def relaxed(self, star_eps, lattice, hydro, domain, lattice_key=None):
        calls.append(lattice_key["lattice_gravity_deficit"])
        # the 1D mass whose model the star stands at: M_lattice (1 - eps_true)^(3/2)
        m_eff = star_eps["mass"] * M_SUN * (1.0 - eps_true) ** 1.5
        law = tabulated_law(lambda rho: lattice.eos.isothermal_pressure(rho, 1e7), *MODEL_DENSITY_RANGE)
        rho_c = model_of_mass(law, m_eff).rho_c
        pos = np.zeros((20, 3)); pos[:, 0] = np.arange(20.0)
        return ParticleSet(pos, np.zeros_like(pos), np.ones(20), np.ones(20), np.full(20, rho_c),
                           np.ones(20)), {"relaxed": 1.0}

    monkeypatch.setattr(wi.WDIgnition, "initial_particles", relaxed)
    p, info, match = SCENE.matched_star(star, spec, None, None, None)
    assert calls[0] == pytest.approx(wi.deficit_guess(2000, wi.core_pressure_excess(spec.eos, spec.model.rho_c, star)))
    assert match["match_attempts"] == len(calls) == 2
    # a star of exactly weaker gravity is matched in one correction, to the 1D solves' accuracy
    assert match["gravity_deficit"] == pytest.approx(eps_true, rel=1e-4)
    assert abs(np.log(p.rho[0] / spec.model.rho_c)) < 1e-3


def test_the_next_deficit_is_the_secant_once_two_tries_bracket_the_target():
    # no bracket: the fixed point 1 - (1 - eps)(M_eff / M)^(2/3)
    assert wi.next_deficit([(0.02, -0.1)], 0.99) == pytest.approx(1.0 - 0.98 * 0.99 ** (2.0 / 3.0), rel=1e-14)
    # the measured n = 2000 sequence: 0.025 -> +0.454, 0.01935 -> -0.1096, 0.02094 -> +0.0401;
    # the secant of the closest pair (0.01935, 0.02094) has its root at 0.020514
    tried = [(0.025, 0.454), (0.01935, -0.1096), (0.02094, 0.0401)]
    assert wi.next_deficit(tried, 1.0) == pytest.approx(0.02094 - 0.0401 * (0.02094 - 0.01935) / (0.0401 + 0.1096))
