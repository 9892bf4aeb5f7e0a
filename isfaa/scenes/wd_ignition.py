"""Carbon ignition in the hot core of a near-Chandrasekhar C/O white dwarf (3D, CGS).

The star: the isothermal 1D model (``temperature``, ``composition``, stellar EOS with the
Coulomb term) of central density ``rho_c``; its mass M is that of the hydrostatic
structure integrated outward from rho_c (``stars.hydrostatic``), and the white_dwarf
scene's ``star_spec`` (its root find of rho_c on M) then rebuilds and caches the model.
Default: rho_c = 2.6e9 g/cc -> M = 1.3694 Msun, R = 1904 km.  The 1D models reach rho_c in
MODEL_RHO_C_RANGE (the bracket of ``model_of_mass``).
The hot core is relaxed with the star: the lattice numbers its particles outward, and every
damped step of the relaxation (``isothermal_rounds``) resets the innermost ones (enclosed
mass <= ``core_mass``) to u(rho, core_temperature) and the rest to u(rho, temperature)
(``relax_energy``); the undamped adiabatic probes test that state, and the one returned is
a probe's start, so the run starts at exactly the temperatures asked, in equilibrium (with
adiabatic rounds, at n = 2000 the core's T spread about 7e8 K by the rounds' compressions,
and its reset to 7e8 K at the start set off a contraction that heated the core's edge by
3-4 % in 1 s).  The core's extra thermal pressure is then in equilibrium: at 2.6e9 g/cc,
P(rho, 7e8 K) / P(rho, 1e7 K) - 1 = 0.90 % (summary ``core_pressure_excess``).  A core
heated after a cold relaxation instead would expand on the dynamical time, and near M_Ch
it expands a lot: at n = 2000 and 7e8 K, rho_c fell from 2.59e9 to 2.26e9 and T_c from
7e8 to 6.58e8 K in 3 s (docs/measurements.md).
The matched star (``rho_c_match``, the default): a relaxed SPH star of n particles stands
where the 1D model of gravity G (1 - eps) stands, eps ~ 1-3 % at n = 1e3-1e4 (SPH's
discretisation error), and near M_Ch d ln rho_c / d ln G = 40, so the star of the 1D
model's mass relaxes to 0.2-0.8 of its rho_c; the hot core's pressure lowers it further.
The scene therefore lays its lattice on the 1D model scaled to G (1 - eps) (the same
rho(r), a mass (1 - eps)^(-3/2) above the model's) and relaxes it with the true G,
correcting eps until the relaxed hot star's centre is within 4 % of rho_c
(``WDIgnition.matched_star``; eps then also holds the hot core's share; summary
``gravity_deficit``, ``mass`` beside ``model_mass``, ``rho_c_over_model``).  Small tests
take ``relax=false`` (the lattice star, far from SPH equilibrium: fine for the machinery,
not for ignition).
Burning (``physics/burning``, burn_box's parameters): no heat conduction, so each
particle burns in place; the run stops when the hottest particle reaches
``stop_temperature`` (``t_runaway``, interpolated in ln T), and the summary gives where
(radius from the centre of mass, density) that particle is.  The reference
``t_runaway_onezone`` is pynucastro's isochoric one-zone runaway (``solutions.onezone``)
at the star's initial rho_c (the central particles' mean) and core_temperature, and
``t_runaway_onezone_densest`` the same at the densest core particle's density, the one
that runs away first; at rho = 2.6e9 it takes 226 s from 6e8 K, 39.8 s from 6.5e8 K,
8.14 s from 7e8 K and 0.489 s from 8e8 K.
"""
from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np

from ..io.gadget import SnapshotUnits
from ..params import COMMON, Param, ParameterError
from ..particles.particle_set import Domain
from ..physics.eos.base import EOSRangeError
from ..stars.hydrostatic import StarModel, integrate_structure, tabulated_law
from ..stars.relax import RelaxationError
from ..units import G_NEWTON, M_SUN
from .base import SceneSetup, make_physics
from .burn_box import (BURNING_PARAMS, NETWORK_TO_EOS, energy_bookkeeping, make_burning, parse_composition,
                       runaway_time)
from .white_dwarf import (MODEL_DENSITY_RANGE, WHITE_DWARF_PARAMS, WhiteDwarf, central_mask, central_values,
                          make_star_eos, star_spec)

MODEL_RHO_C_RANGE = (1e5, 1e11)  # g/cc: model_of_mass's bracket in rho_c (stars/hydrostatic.py)
MATCH_TOLERANCE = 0.04  # the matched star's relaxed rho_c within this (in ln) of the 1D model's
MATCH_ATTEMPTS = 4      # relaxations tried before the matched star is an error
# deficit_guess: eps = 0.0205 (2000 / n)^0.5 (the default star matched at n = 2000, the
# exponent of the 1.2 Msun star's eps from n = 2000 to 8000: docs/measurements.md)
DEFICIT_AT_2000, DEFICIT_EXPONENT = 0.0205, 0.5
# and + 0.19 x the core's pressure excess (n = 2000, 7e8 K: the excess 0.90 % moved the
# matched eps from 0.0205 to 0.0222)
DEFICIT_PER_CORE_EXCESS = 0.19
ONEZONE_TIME_FACTOR = 10.0  # the one-zone reference integrates up to this x t_end (nan if no runaway)

# the white dwarf's star-building, gravity, viscosity and solver defaults; the mass follows
# from rho_c, the EOS is the stellar one (burning needs T and per-particle Y_e, abar)
_STAR_PARAMS = {k: p for k, p in WHITE_DWARF_PARAMS.items()
                if k not in ("mass", "eos", "coulomb", "composition", "temperature", "n", "t_end", "snap_dt",
                             "pulse_velocity")}

IGNITION_PARAMS = {
    "rho_c": Param(2.6e9, float, "g/cm^3", f"central density of the isothermal 1D model (sets the star's mass; "
                   f"models reach {MODEL_RHO_C_RANGE[0]:g} .. {MODEL_RHO_C_RANGE[1]:g})", positive=True),
    "core_temperature": Param(7e8, float, "K", "temperature given to the core after the relaxation",
                              positive=True),
    "core_mass": Param(0.1, float, "Msun", "mass of the hot core (the particles nearest the centre of mass)",
                       positive=True),
    "temperature": Param(1e7, float, "K", "temperature of the envelope and of the isothermal 1D model",
                         positive=True),
    "composition": Param("C12:0.5,O16:0.5", str, "", "mass fractions of the network's nuclides (p, he4, c12, "
                         "o16, ne20, na23, mg24), e.g. 'C12:0.5,O16:0.5'"),
    "n": Param(10000, int, "particles", "number of SPH particles", minimum=100),
    "rho_c_match": Param(True, bool, "", "build the particle star whose relaxed centre has rho_c (its mass a "
                         "little above the 1D model's: SPH's force error at finite n, which near M_Ch lowers "
                         "the relaxed rho_c of the 1D mass to 0.2-0.8 of the model's), else the star of the 1D "
                         "model's mass"),
    "gravity_deficit": Param(None, float, "", "SPH's effective gravity deficit eps of the matched star (its "
                             "lattice is the 1D model at G (1 - eps)); none = found by relaxing and correcting "
                             "until the centre is within 4 % of rho_c", minimum=0.0, maximum=0.2, optional=True),
}


@lru_cache(maxsize=16)
def model_mass(composition: str, temperature: float, rho_c: float, coulomb: bool) -> float:
    """Mass (g) of the isothermal hydrostatic model of central density ``rho_c``, with the
    pressure law the white_dwarf scene's 1D models use (``_star_spec``)."""
    eos = make_star_eos("stellar", composition, coulomb)
    try:
        law = tabulated_law(lambda rho: eos.isothermal_pressure(rho, temperature), *MODEL_DENSITY_RANGE)
        return integrate_structure(law, rho_c).mass
    except (EOSRangeError, RuntimeError) as err:
        raise ParameterError(f"parameter 'rho_c' = {rho_c:g} g/cc: no isothermal model at T = {temperature:g} K "
                             f"({err})") from None


def eos_composition(burning, xmass: np.ndarray) -> str:
    """The stellar EOS's composition string of network mass fractions (e.g. 'C12:0.5,O16:0.5')."""
    return ",".join(f"{NETWORK_TO_EOS[s]}:{float(x)!r}" for s, x in zip(burning.species, xmass) if x > 0)


class WDIgnition(WhiteDwarf):
    name = "wd_ignition"
    description = "near-Chandrasekhar C/O white dwarf with a hot core running away by carbon burning (CGS)"
    physics_terms = ("continuity", "pressure", "viscosity", "gravity", "burning")
    implicit_advice = ("implicit K = 100, theta 1/2 (integrator=implicit): at n = 1e4 (7e8 K core) it ran away "
                       "0.8 % before explicit at 2.2x its speed, holding K = 100 (0.2 t_dyn) until the burning's "
                       "bound took over; Newton does not reach K = 300 on these stars (docs/scenes/burning.md)")
    # the core's T must be the one asked when the run starts, and the star in equilibrium with it
    isothermal_rounds = True
    params = {**IGNITION_PARAMS, **_STAR_PARAMS, **BURNING_PARAMS,
              "t_end": Param(20.0, float, "s", "end time, if the runaway has not stopped the run before "
                             "(one-zone runaway at the defaults: 8.1 s)", positive=True),
              "snap_dt": Param(1.0, float, "s", "simulated time between snapshots", positive=True),
              # the quasi-static preset's 3e-3 leaves the energy residual, with the burn's steep
              # source in it, unconverged: at n = 2000 that run ran away 8.1 % before explicit,
              # at 1e-6 1.6 % (docs/measurements.md, "The relaxed star's central density")
              "newton_tol": replace(COMMON["newton_tol"], default=1e-6),
              # theta 0.6 (the white dwarf's) drifts by ~1e-4 |E_grav| at these steps, 3x the energy
              # the runaway releases: at n = 2000, K = 100 it ran away 3.0 % after explicit, the
              # centred theta 0.3 % (docs/measurements.md, "The implicit ignition steps")
              "theta": replace(COMMON["theta"], default=0.5)}

    # -- the star ---------------------------------------------------------------------
    def star_values(self, values) -> dict:
        """The white_dwarf scene's parameters of this star: its mass from rho_c, the stellar
        EOS, the composition in the EOS's spelling (ParameterError where there is no model)."""
        lo, hi = MODEL_RHO_C_RANGE
        if not lo <= values["rho_c"] <= hi:
            raise ParameterError(f"parameter 'rho_c' = {values['rho_c']:g} g/cc is outside the 1D models' "
                                 f"range [{lo:g}, {hi:g}] g/cc")
        burning = make_burning(values)
        comp = eos_composition(burning, parse_composition(burning, values["composition"]))
        mass = model_mass(comp, values["temperature"], values["rho_c"], values["coulomb"])
        return {**values, "mass": mass / M_SUN, "eos": "stellar", "composition": comp, "pulse_velocity": 0.0}

    def matched_star(self, star: dict, spec, hydro, domain, deficit: float | None) -> tuple:
        """The relaxed star (its hot core relaxed with it) whose centre has the 1D model's
        rho_c, its relaxation's info and the match's (eps, relaxations).

        A relaxed SPH star of n particles stands where the 1D model of gravity G (1 - eps)
        stands (eps ~ 1-3 %, ~n^(-1/2): the discretisation error of SPH's pressure force and
        softened gravity, docs/scenes/white_dwarfs.md), and near M_Ch a small eps moves rho_c a lot
        (d ln rho_c / d ln G = 40 at 2.6e9 g/cc).  So the lattice is laid on the 1D model
        scaled to G (1 - eps) (``scaled_model``: same rho(r) shape, mass x (1 - eps)^(-3/2))
        and relaxed with the true G.  With ``deficit`` None, eps starts at
        ``deficit_guess(n)`` and is corrected after each relaxation from the 1D mass M_eff
        whose model has the relaxed centre's density: 1 - eps' = (1 - eps)(M_eff / M)^(2/3)
        (exact if eps did not change with the mass), or, once two relaxations bracket rho_c,
        by the secant of ln(rho_c / target) on eps between them; until the centre is within
        MATCH_TOLERANCE of rho_c (each relaxation is cached).
        """
        target = spec.model.rho_c
        tried: list[tuple[float, float]] = []  # (eps, ln(relaxed rho_c / target))
        if deficit is None and not star["relax"]:  # the lattice star is the model's: eps = 0
            deficit = 0.0
        eps = deficit_guess(star["n"], core_pressure_excess(spec.eos, target, star)) if deficit is None else deficit
        for attempt in range(1, MATCH_ATTEMPTS + 1):
            lattice = replace(spec, model=scaled_model(spec.model, eps))
            star_eps = {**star, "mass": lattice.model.mass / M_SUN}
            p, info = self.initial_particles(star_eps, lattice, hydro, domain,
                                             {"lattice_gravity_deficit": eps, "lattice_rho_c": target,
                                              **hot_core_key(star)})
            rho_c = float(np.mean(p.rho[central_mask(p)]))
            if deficit is not None or abs(np.log(rho_c / target)) <= MATCH_TOLERANCE:
                return p, info, {"gravity_deficit": eps, "match_attempts": float(attempt)}
            tried.append((eps, float(np.log(rho_c / target))))
            eps = next_deficit(tried, model_mass(star["composition"], star["temperature"], rho_c, star["coulomb"])
                               / spec.model.mass)
        raise RelaxationError(f"the matched star's centre did not come within {MATCH_TOLERANCE:.0%} of rho_c = "
                              f"{target:.4g} g/cc in {MATCH_ATTEMPTS} relaxations (last: {rho_c:.4g}); give "
                              f"'gravity_deficit' (last: {eps:.4g}) or set rho_c_match = false")

    @staticmethod
    def relax_energy(values, spec, lattice):
        """The relaxation's u(p) of its isothermal phase: the hot core's particles (by id: the
        lattice's are numbered outward) at core_temperature, the rest at temperature."""
        hot = core_count(values["core_mass"] * M_SUN, lattice.mass[0])

        def energy(p):
            return spec.eos.energy(p.rho, np.where(p.ids < hot, values["core_temperature"], values["temperature"]))
        return energy

    def validate(self, values) -> None:
        if values["stop_temperature"] <= values["core_temperature"]:
            raise ParameterError(f"parameter 'stop_temperature' = {values['stop_temperature']:g} must exceed "
                                 f"'core_temperature' = {values['core_temperature']:g}")
        star = self.star_values(values)
        star_spec(star)
        mass, particle = star["mass"], star["mass"] / values["n"]
        if values["core_mass"] >= mass:
            raise ParameterError(f"parameter 'core_mass' = {values['core_mass']:g} Msun must be below the star's "
                                 f"mass {mass:.5g} Msun (rho_c = {values['rho_c']:g} g/cc)")
        if values["core_mass"] < particle:
            raise ParameterError(f"parameter 'core_mass' = {values['core_mass']:g} Msun holds no particle (each "
                                 f"has {particle:.3g} Msun at n = {values['n']})")

    def build(self, values) -> SceneSetup:
        star = self.star_values(values)
        spec = star_spec(star)
        burning = make_burning(values)
        xmass = parse_composition(burning, values["composition"])
        domain = Domain.open(3, spec.model.radius)
        hydro = make_physics(star, 3, domain, WhiteDwarf.physics_terms, spec.eos, G_NEWTON, values["softening"])
        if values["rho_c_match"]:
            p, info, match = self.matched_star(star, spec, hydro, domain, values["gravity_deficit"])
        else:  # the star of the 1D model's mass, relaxed with its hot core, without burning
            (p, info), match = self.initial_particles(star, spec, hydro, domain, hot_core_key(star)), \
                {"gravity_deficit": 0.0}
        core = hot_core(p, values["core_mass"] * M_SUN)
        temp = np.full(p.n, values["temperature"])
        temp[core] = values["core_temperature"]
        p.u = spec.eos.energy(p.rho, temp)
        p.xmass = np.tile(xmass, (p.n, 1))
        p.ye, p.abar, _ = burning.moments(p.xmass)
        centre = central_mask(p)
        hot = spec.eos.thermo(p.rho[centre], np.full(len(centre), values["core_temperature"])).pressure
        cold = spec.eos.thermo(p.rho[centre], np.full(len(centre), values["temperature"])).pressure
        data = {"spec": spec, "relax": info, "match": match, "rho_max_initial": float(np.max(p.rho[core])),
                "xmass0": xmass, "core": core, "mass": star["mass"],
                "core_pressure_excess": float(np.mean(hot / cold) - 1.0)}
        return SceneSetup(p, domain, replace(hydro, burning=burning), SnapshotUnits.cgs(), data=data)

    # -- per step -----------------------------------------------------------------------
    def stop_reason(self, setup, p, t, values) -> str:
        t_max = float(np.max(setup.physics.eos_state(p).temperature))
        if t_max >= values["stop_temperature"]:
            return f"hottest particle at T = {t_max:.4g} K >= stop_temperature = {values['stop_temperature']:.4g} K"
        return ""

    def diagnostics(self, setup, p, t, values) -> dict[str, float]:
        temp = setup.physics.eos_state(p).temperature
        k = int(np.argmax(temp))
        com = np.sum(p.mass[:, None] * p.pos, axis=0) / np.sum(p.mass)
        central = central_values(setup, p)
        return {"rho_c": central["rho_c"], "T_c": central["T_c"], "T_max": float(temp[k]),
                "r_hottest": float(np.linalg.norm(p.pos[k] - com)), "rho_hottest": float(p.rho[k])}

    def summary(self, setup, p, t, series, values) -> dict[str, float]:
        spec = setup.data["spec"]
        stop = values["stop_temperature"]
        ran_away = bool(series["T_max"][-1] >= stop)
        nan = float("nan")
        e_grav0 = abs(float(series["e_pot"][0]))
        burned = series["e_tot"] - series["e_tot"][0] - series["e_nuc"] + series["e_nu"]
        out = {
            "t_runaway": runaway_time(series["t"], series["T_max"], stop),
            "runaway_radius": float(series["r_hottest"][-1]) if ran_away else nan,
            "runaway_density": float(series["rho_hottest"][-1]) if ran_away else nan,
            **energy_bookkeeping(series),
            "e_kin_max": float(np.max(series["e_kin"])),
            "e_kin_max_over_e_grav": float(np.max(series["e_kin"])) / e_grav0,
            # the hydrodynamics' and gravity's own drift, the burning's energy taken out
            "energy_drift_over_e_grav": float(np.max(np.abs(burned))) / e_grav0,
            "model_mass": setup.data["mass"], "mass": float(np.sum(p.mass)) / M_SUN,
            **setup.data["match"], "model_rho_c": spec.model.rho_c, "model_radius": spec.model.radius,
            "rho_c_over_model": float(series["rho_c"][0]) / spec.model.rho_c,
            "rho_c_initial": float(series["rho_c"][0]), "rho_c_final": float(series["rho_c"][-1]),
            "rho_c_min_over_initial": float(np.min(series["rho_c"]) / series["rho_c"][0]),
            "T_c_initial": float(series["T_c"][0]), "T_c_final": float(series["T_c"][-1]),
            "T_max_final": float(series["T_max"][-1]),
            "core_particles": float(len(setup.data["core"])),
            "core_mass_actual": float(np.sum(p.mass[setup.data["core"]])) / M_SUN,
            "core_pressure_excess": setup.data["core_pressure_excess"],
            "t_dyn": spec.t_dyn, "dynamical_times": t / spec.t_dyn,
        }
        out["t_runaway_onezone"] = onezone_time(setup, values, out["rho_c_initial"])
        # the densest particle runs away first (no conduction: each burns in place): the
        # one-zone time at its density is the reference of a star that neither moves nor mixes
        out["rho_max_initial"] = setup.data["rho_max_initial"]
        out["t_runaway_onezone_densest"] = onezone_time(setup, values, out["rho_max_initial"])
        out.update({f"relax_{k}" if not k.startswith("relax") else k: v for k, v in setup.data["relax"].items()})
        return out


def scaled_model(model: StarModel, deficit: float) -> StarModel:
    """The hydrostatic model of gravity G (1 - deficit) with ``model``'s rho(r) and P(r) shape:
    r -> a r, m -> a^3 m with a = (1 - deficit)^(-1/2) (the homology of dm/dr = 4 pi r^2 rho,
    dP/dr = -G m rho / r^2 at fixed rho and P)."""
    a = (1.0 - deficit) ** -0.5
    return StarModel(model.r * a, model.m * a**3, model.rho, model.pressure)


def next_deficit(tried: list[tuple[float, float]], mass_ratio: float) -> float:
    """The matched star's next eps from the (eps, ln(rho_c / target)) tried so far and the
    last relaxed star's M_eff / M: the secant between the closest pair of opposite signs,
    else the fixed point 1 - (1 - eps)(M_eff / M)^(2/3) (see ``WDIgnition.matched_star``)."""
    eps, g = tried[-1]
    above = [t for t in tried if t[1] > 0]
    below = [t for t in tried if t[1] < 0]
    if above and below:
        (e1, g1), (e2, g2) = min(above, key=lambda t: t[1]), max(below, key=lambda t: t[1])
        return e1 - g1 * (e2 - e1) / (g2 - g1)
    return 1.0 - (1.0 - eps) * mass_ratio ** (2.0 / 3.0)


def deficit_guess(n: int, excess: float = 0.0) -> float:
    """First guess of the matched star's eps at n particles: SPH's share, measured on relaxed
    stars, plus the hot core's, in proportion to its pressure excess at rho_c
    (docs/measurements.md, "The relaxed star's central density")."""
    return DEFICIT_AT_2000 * (2000.0 / n) ** DEFICIT_EXPONENT + DEFICIT_PER_CORE_EXCESS * excess


def core_count(core_mass: float, particle_mass: float) -> int:
    """How many equal-mass particles the hot core holds: those whose enclosed mass (their own
    included) is <= ``core_mass``."""
    return int(np.floor(core_mass / particle_mass * (1.0 + 1e-12)))


def hot_core(p, core_mass: float) -> np.ndarray:
    """Rows of the hot core's particles: the lattice's innermost ``core_count`` by id (the
    lattice numbers its particles outward, and the relaxation heats these ids)."""
    return np.flatnonzero(p.ids < core_count(core_mass, p.mass[0]))


def core_pressure_excess(eos, rho: float, values) -> float:
    """P(rho, core_temperature) / P(rho, temperature) - 1: the hot core's extra pressure."""
    hot, cold = (float(eos.thermo(np.array([rho]), np.array([values[k]])).pressure[0])
                 for k in ("core_temperature", "temperature"))
    return hot / cold - 1.0


def hot_core_key(values) -> dict:
    """What the hot core adds to a relaxed star's cache key."""
    return {"core_temperature": values["core_temperature"], "core_mass": values["core_mass"],
            "relax_rounds": "isothermal"}


def onezone_time(setup, values, rho_c: float) -> float:
    """pynucastro's isochoric one-zone runaway time from (rho_c, core_temperature), up to
    ONEZONE_TIME_FACTOR t_end (nan without pynucastro or without a runaway by then)."""
    from .solutions import onezone
    if not onezone.available():
        return float("nan")
    ref = onezone.onezone_runaway(rho_c, values["core_temperature"], setup.data["xmass0"], setup.physics.eos,
                                  t_stop=values["stop_temperature"], screening=values["screening"],
                                  neutrinos=values["neutrinos"], t_max=ONEZONE_TIME_FACTOR * values["t_end"])
    return ref.t_runaway
