"""A white dwarf in hydrostatic equilibrium (3D, CGS): the seed's target system.

Build: the 1D isothermal structure dm/dr = 4 pi r^2 rho, dP/dr = -G m rho / r^2 with
the chosen EOS at the initial temperature (isfaa.stars.hydrostatic); equal-mass
particles on a stretched fcc lattice matching m(r) (isfaa.stars.placement); SPH
density and h by the consistent summation; damped relaxation to SPH equilibrium
(isfaa.stars.relax), cached on disk by every parameter that changes the model
(isfaa.stars.cache).  The run then evolves the star from rest: a stable integrator
keeps rho_c, the energies and the virial balance 3 int P/rho dm + E_grav = 0.
Cold-limit reference (GUIDE section 4, mu_e = 2): 1.2 Msun -> rho_c 1.18e8 g/cc, R 4165 km.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..integrators.state import NumericalInstability
from ..io.gadget import SnapshotUnits
from ..params import COMMON, Param, ParameterError
from ..particles.particle_set import Domain, ParticleSet
from ..physics.density import consistent_density, smoothing_length
from ..physics.eos.base import EOSRangeError
from ..physics.eos.degenerate import DegenerateIdeal
from ..physics.gravity import DEFAULT_OPENING_ANGLE, JACOBIANS
from ..physics.eos.stellar import StellarEOS, composition_from_spec
from ..stars import cache
from ..stars.hydrostatic import StarModel, model_of_mass, tabulated_law
from ..stars.pairing import pairing_summary
from ..stars.placement import stretched_lattice
from ..stars.relax import RelaxationError, RelaxOptions, relax_star
from ..units import G_NEWTON, M_SUN
from .base import Scene, SceneSetup, make_physics

MODEL_DENSITY_RANGE = (1e-5, 1e11)  # g/cc: the 1D models' isotherm is sampled here (surface 1e-10 rho_c)
CENTRAL_PARTICLES = 16  # rho_c, T_c: means over the particles nearest the centre of mass
EOS_CHOICES = ("stellar", "degenerate_ideal")

WHITE_DWARF_PARAMS = {
    "mass": Param(1.2, float, "Msun", "white-dwarf mass", positive=True),
    "composition": Param("C12:0.5,O16:0.5", str, "", "mass fractions, e.g. 'C12:0.5,O16:0.5'"),
    "temperature": Param(1e7, float, "K", "temperature of the isothermal initial model", positive=True),
    "n": Param(5000, int, "particles", "number of SPH particles", minimum=100),
    "eos": Param("stellar", str, "", "equation of state: ions + e-/e+ Fermi gas + radiation (stellar), or "
                 "cold electrons + ideal ions (degenerate_ideal)", choices=EOS_CHOICES),
    # off: the Chandrasekhar check (rho_c, R of the 1D model) is for the ideal Fermi gas
    "coulomb": Param(False, bool, "", "add the ion-ion Coulomb correction (liquid one-component plasma of "
                     "the mean ion, Potekhin & Chabrier 2000) to the stellar EOS"),
    "softening": Param(None, float, "cm", "fixed gravitational softening (none = adaptive, h)",
                       positive=True, optional=True),
    "softening_grad_h": Param(True, bool, "", "adaptive softening: the force of its change with h (Price & Monaghan "
                              "2007), which keeps the energy conserved as the density changes"),
    "gravity": Param("tree", str, "", "self-gravity solver: Barnes-Hut tree or direct summation",
                     choices=("tree", "direct")),
    "opening_angle": Param(DEFAULT_OPENING_ANGLE, float, "", "tree opening angle (rms force error "
                           "<= 1e-3 at the default)", positive=True, maximum=1.5),
    # not in MODEL_KEYS: only the implicit Newton matrix reads it
    "gravity_jacobian": Param("spherical", str, "", "gravity blocks of the implicit Newton matrix: neighbour "
                              "pairs only (near), or also the far field of a spherical star on each particle "
                              "(spherical)",
                              choices=JACOBIANS),
    "relax": Param(True, bool, "", "relax the particle star to SPH equilibrium (cached)"),
    # not in MODEL_KEYS: a relaxation returns the state of its first passing probe, whatever the limit
    "relax_max_time": Param(30.0, float, "t_dyn", "give up relaxing (an error) after this much simulated "
                            "time", positive=True),
    "t_end": Param(15.0, float, "s", "end time (~10 dynamical times at 1.2 Msun)", positive=True),
    "snap_dt": Param(1.5, float, "s", "simulated time between snapshots", positive=True),
    # not in MODEL_KEYS: added to the (cached) relaxed star at t = 0
    "pulse_velocity": Param(0.0, float, "cm/s", "radial velocity v = pulse_velocity r / R (R the 1D model's "
                            "radius) given to the star at t = 0: excites its radial pulsation, to measure how a "
                            "scheme damps it (summary: pulse_amplitude_*); 0 = from rest"),
    # a star in equilibrium: alpha = 1 on particle noise doubles T_c in ~10 t_dyn (the thermal
    # energy is ~1e-4 of u in the degenerate core), so alpha follows the shock switch here
    "alpha_switch": Param("cullen-dehnen", str, "", "per-particle viscosity alpha: constant (none) or the "
                          "Cullen & Dehnen (2010) shock switch, alpha in [alpha_min, alpha]",
                          choices=("none", "cullen-dehnen")),
    # the implicit energy unknown is the thermal part u - u_c(rho): with u itself, the step's
    # error in u (~1e4 times the thermal energy in the core) fell on T (docs/measurements.md,
    # "The thermal energy unknown")
    "implicit_energy": replace(COMMON["implicit_energy"], default="thermal"),
    # the fastest implicit settings measured on the relaxed star at its tolerances (1e4
    # particles, 15 s: 3.79x explicit; docs/measurements.md, "The adaptive softening's grad-h
    # force"): the quiet Wendland C2 model, the quasi-static preset, theta 0.6, K = 45
    "solver_preset": replace(COMMON["solver_preset"], default="quasi-static"),
    "theta": replace(COMMON["theta"], default=0.6),
    "courant_multiple": replace(COMMON["courant_multiple"], default=45.0),
    "kernel": replace(COMMON["kernel"], default="wendland_c2"),
    "relax_tol": Param(5e-6, float, "", "relaxed when E_kin < relax_tol |E_grav| (a quiet model: the "
                       "implicit steps do not chase the particle noise)", positive=True),
    "seed": Param(0, int, "", "random seed of the lattice's perturbation", minimum=0),
}

# everything that changes the relaxed particle model (the cache key)
MODEL_KEYS = ("mass", "composition", "temperature", "n", "eos", "coulomb", "kernel", "eta", "alpha",
              "beta", "visc_eps", "balsara", "alpha_switch", "alpha_min", "grad_h", "softening", "softening_grad_h",
              "gravity", "opening_angle", "relax_tol", "seed", "courant", "force_factor")


@dataclass(frozen=True)
class StarSpec:
    """The 1D model a scene starts from."""

    eos: object
    temperature: float
    model: StarModel

    @property
    def t_dyn(self) -> float:
        """1 / sqrt(G rho_mean)."""
        rho_mean = 3.0 * self.model.mass / (4.0 * np.pi * self.model.radius**3)
        return 1.0 / np.sqrt(G_NEWTON * rho_mean)


def make_star_eos(name: str, composition: str, coulomb: bool = False):
    try:
        comp = composition_from_spec(composition)
    except ValueError as err:
        raise ParameterError(f"parameter 'composition' = {composition!r}: {err}") from None
    if name == "stellar":
        return StellarEOS(comp, coulomb=coulomb)
    if coulomb:
        raise ParameterError(f"parameter 'coulomb' = true needs eos = 'stellar' (eos = {name!r} has no "
                             f"Coulomb term)")
    if name == "degenerate_ideal":
        return DegenerateIdeal(comp.mu_e, comp.abar)
    raise ParameterError(f"parameter 'eos' = {name!r} is not allowed; choose one of: {', '.join(EOS_CHOICES)}")


def star_spec(values) -> StarSpec:
    """Solve the isothermal 1D structure; ParameterError if no such star exists."""
    return _star_spec(values["eos"], values["composition"], values["temperature"], values["mass"],
                      values["coulomb"])


@lru_cache(maxsize=16)  # a pure function of its arguments: validate() and build() share it
def _star_spec(eos_name: str, composition: str, temperature: float, mass: float,
               coulomb: bool = False) -> StarSpec:
    """The EOS and the 1D model; the model is cached on disk (solving it takes ~10 s:
    a root search in rho_c over adaptive ODE integrations), so every run and every
    campaign plan after the first reads it back."""
    eos = make_star_eos(eos_name, composition, coulomb)
    key = {"kind": "hydrostatic_1d", "eos": eos_name, "composition": composition, "temperature": temperature,
           "mass": mass, "density_range": MODEL_DENSITY_RANGE}
    if coulomb:  # absent when off, so the models solved before the switch existed stay valid
        key["coulomb"] = True
    path = cache.model_path("star1d", key)
    profiles = cache.load_profiles(path, ("r", "m", "rho", "pressure"))
    if profiles is not None:
        return StarSpec(eos, temperature, StarModel(**profiles))
    try:
        law = tabulated_law(lambda rho: eos.isothermal_pressure(rho, temperature), *MODEL_DENSITY_RANGE)
        model = model_of_mass(law, mass * M_SUN)
    except ValueError as err:
        raise ParameterError(f"parameter 'mass' = {mass} Msun: {err}") from None
    cache.save_profiles(path, {"r": model.r, "m": model.m, "rho": model.rho, "pressure": model.pressure}, key)
    return StarSpec(eos, temperature, model)


def homologous_velocity(p: ParticleSet, v_surface: float, radius: float) -> np.ndarray:
    """v = v_surface (x - x_com) / radius: a homologous expansion (v_surface > 0) or
    contraction about the centre of mass, close to the fundamental radial mode's shape."""
    com = np.sum(p.mass[:, None] * p.pos, axis=0) / np.sum(p.mass)
    return v_surface * (p.pos - com) / radius


def pulse_amplitudes(t: np.ndarray, rho_c: np.ndarray) -> dict[str, float]:
    """Half the peak-to-peak of rho_c / rho_c(0) - 1 over the first and the last third of
    the run, and their ratio (last / first): how much of a radial pulsation survives.  Read
    at the recorded steps, so a step of 1/10 of the period can miss a peak by up to
    1 - cos(pi / 10) ~ 5 % of the amplitude."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(rho_c, dtype=float) / float(rho_c[0]) - 1.0
    span = t[-1] - t[0]
    first = x[t <= t[0] + span / 3.0]
    last = x[t >= t[-1] - span / 3.0]
    a_first, a_last = 0.5 * float(np.ptp(first)), 0.5 * float(np.ptp(last))
    return {"pulse_amplitude_first": a_first, "pulse_amplitude_last": a_last,
            "pulse_amplitude_ratio": a_last / a_first if a_first > 0 else float("nan")}


def central_mask(p: ParticleSet, k: int = CENTRAL_PARTICLES) -> np.ndarray:
    """Indices of the k particles nearest the centre of mass."""
    com = np.sum(p.mass[:, None] * p.pos, axis=0) / np.sum(p.mass)
    r2 = np.sum((p.pos - com) ** 2, axis=1)
    return np.argpartition(r2, min(k, p.n) - 1)[: min(k, p.n)]


def central_values(setup: SceneSetup, p: ParticleSet) -> dict[str, float]:
    """rho_c and (where the EOS has a temperature) T_c: means over the CENTRAL_PARTICLES
    particles nearest the centre of mass."""
    core = central_mask(p)
    out = {"rho_c": float(np.mean(p.rho[core]))}
    state = setup.physics.eos_state(p, core)
    if state.temperature is not None:
        out["T_c"] = float(np.mean(state.temperature))
    return out


class WhiteDwarf(Scene):
    name = "white_dwarf"
    description = "relaxed 3D white dwarf in hydrostatic equilibrium (CGS) vs its 1D model"
    physics_terms = ("continuity", "pressure", "viscosity", "gravity")
    implicit_advice = ("implicit K = 45, theta 0.6 (the quasi-static preset, the defaults): 3.79x faster than "
                       "explicit on the 1e4 star over 15 s at equal accuracy; K = 10-1000 all pay (1.8-3.8x)")
    params = WHITE_DWARF_PARAMS
    name_of_model = "white_dwarf"  # cache entry shared by every scene built on this star
    isothermal_rounds = False  # RelaxOptions.isothermal_rounds of this scene's relaxation

    def validate(self, values) -> None:
        star_spec(values)

    # -- build -----------------------------------------------------------------
    def build(self, values) -> SceneSetup:
        spec = star_spec(values)
        domain = Domain.open(3, spec.model.radius)
        physics = make_physics(values, 3, domain, self.physics_terms, spec.eos, G_NEWTON, values["softening"])
        particles, info = self.initial_particles(values, spec, physics, domain)
        if values["pulse_velocity"] != 0.0:
            particles.vel = particles.vel + homologous_velocity(particles, values["pulse_velocity"], spec.model.radius)
        pairing = pairing_summary(particles.pos, particles.h)  # of the model, before any step
        return SceneSetup(particles, domain, physics, SnapshotUnits.cgs(),
                          data={"spec": spec, "relax": info, "pairing": pairing})

    def initial_particles(self, values, spec: StarSpec, physics, domain,
                          lattice_key: dict | None = None) -> tuple[ParticleSet, dict]:
        """The relaxed star (cached), or the lattice star with ``relax`` off.  ``lattice_key``:
        what else sets the lattice's profile when it is not the 1D model of ``values["mass"]``
        (added to the cache key)."""
        if not values["relax"]:
            return self.lattice_star(values, spec, physics, domain), {"relaxed": 0.0}
        key = {k: values[k] for k in MODEL_KEYS if k != "coulomb" or values[k]}  # off: the keys before it
        key.update(lattice_key or {})
        path = cache.model_path(self.name_of_model, key)
        with cache.model_lock(path):  # jobs started together relax a model once; the others load it
            cached = cache.load_model(path)
            if cached is not None:
                return cached[0], {**cached[1], "from_cache": 1.0}
            return self.relaxed_star(values, spec, physics, domain, key, path)

    def relaxed_star(self, values, spec: StarSpec, physics, domain, key: dict, path) -> tuple[ParticleSet, dict]:
        """The lattice star relaxed to E_kin < relax_tol |E_grav|, saved to the cache at ``path``."""
        p = self.lattice_star(values, spec, physics, domain)
        iso = self.relax_energy(values, spec, p)
        opt = RelaxOptions(spec.t_dyn, values["relax_tol"], max_time=values["relax_max_time"],
                           courant=values["courant"], force_factor=values["force_factor"],
                           isothermal_rounds=self.isothermal_rounds)
        try:
            res = relax_star(physics, domain, p, values["eta"], iso, opt, log=lambda s: print(s, file=sys.stderr))
        except (NumericalInstability, EOSRangeError) as err:  # e.g. a surface particle's u below zero
            raise RelaxationError(f"white-dwarf relaxation broke down ({err}): the star these model "
                                  f"parameters build is not stable under relaxation; nothing was written or "
                                  f"cached") from None
        if not res.converged:
            raise RelaxationError(f"white-dwarf relaxation did not reach E_kin < {values['relax_tol']:g} |E_grav| "
                                  f"in {opt.max_time:g} t_dyn (its last probe reached {res.e_kin_ratio:.3g}); "
                                  f"choose a larger relax_tol (default {self.params['relax_tol'].default:g}) "
                                  f"or relax_max_time (default {self.params['relax_max_time'].default:g})")
        info = {"relaxed": 1.0, "relax_time": res.time, "relax_steps": float(res.steps),
                "relax_e_kin_ratio": res.e_kin_ratio, "relax_probes": float(res.probes)}
        cache.save_model(path, res.particles, key, info)
        return res.particles, {**info, "from_cache": 0.0}

    @staticmethod
    def relax_energy(values, spec: StarSpec, lattice: ParticleSet):
        """The relaxation's u(p) of its isothermal phase: u(rho, T0) at the 1D model's T0."""
        return lambda p: spec.eos.energy(p.rho, spec.temperature)

    @staticmethod
    def lattice_star(values, spec: StarSpec, physics, domain) -> ParticleSet:
        """Stretched lattice, model-density h, consistent SPH density, isothermal u."""
        pos, mass = stretched_lattice(spec.model, values["n"], values["seed"])
        r = np.sqrt(np.sum(pos**2, axis=1))
        rho_model = np.maximum(spec.model.density_at(r), 1e-6 * spec.model.rho_c)
        h0 = smoothing_length(mass, rho_model, values["eta"], 3)
        rho, h = consistent_density(pos, mass, h0, physics.kernel, values["eta"], domain.box_lengths(), domain.lo)
        u = spec.eos.energy(rho, spec.temperature)
        return ParticleSet(pos, np.zeros_like(pos), mass, u, rho, h)

    # -- diagnostics -----------------------------------------------------------
    def diagnostics(self, setup, p, t, values) -> dict[str, float]:
        central = central_values(setup, p)
        return {"rho_c": central.pop("rho_c"), "rho_max": float(np.max(p.rho)), **central}

    def summary(self, setup, p, t, series, values) -> dict[str, float]:
        spec: StarSpec = setup.data["spec"]
        model = spec.model
        e_grav0 = abs(series["e_pot"][0])
        eos = setup.physics.eos_state(p)
        thermal = 3.0 * float(np.sum(p.mass * eos.pressure / p.rho))
        com = np.sum(p.mass[:, None] * p.pos, axis=0) / np.sum(p.mass)
        r = np.sort(np.sqrt(np.sum((p.pos - com) ** 2, axis=1)))
        out = {
            "t_dyn": spec.t_dyn, "dynamical_times": t / spec.t_dyn,
            "model_rho_c": model.rho_c, "model_radius": model.radius, "model_e_grav": model.gravitational_energy(),
            "rho_c_initial": float(series["rho_c"][0]), "rho_c_final": float(series["rho_c"][-1]),
            # the particle star's centre against its 1D model's: SPH's O(h^2) force error, which
            # the near-Chandrasekhar structure amplifies (docs/scenes/white_dwarfs.md)
            "rho_c_over_model": float(series["rho_c"][0]) / model.rho_c,
            "rho_c_max_rel_change": float(np.max(np.abs(series["rho_c"] / series["rho_c"][0] - 1.0))),
            "e_kin_max_over_e_grav": float(np.max(series["e_kin"]) / e_grav0),
            # the integrator's drift: the energy that sources (accretion loads) added is taken out
            "energy_drift_over_e_grav": float(np.max(np.abs(series["e_tot"] - series["e_tot"][0]
                                                            - series.get("e_sources", 0.0))) / e_grav0),
            "e_grav_initial": float(series["e_pot"][0]), "e_grav_final": float(series["e_pot"][-1]),
            "e_int_initial": float(series["e_int"][0]),
            "virial_ratio": thermal / abs(float(series["e_pot"][-1])),
            "radius_99": float(r[int(0.99 * (len(r) - 1))]), "radius_max": float(r[-1]),
        }
        if "T_c" in series:
            out["T_c_initial"], out["T_c_final"] = float(series["T_c"][0]), float(series["T_c"][-1])
        if values["pulse_velocity"] != 0.0:
            out.update(pulse_amplitudes(series["t"], series["rho_c"]))
        out.update({f"relax_{k}" if not k.startswith("relax") else k: v for k, v in setup.data["relax"].items()})
        out.update({f"{k}_initial": v for k, v in setup.data["pairing"].items()})
        out.update({f"{k}_final": v for k, v in pairing_summary(p.pos, p.h).items()})
        return out
