"""A uniform periodic box of carbon-oxygen matter at rest, burning: the one-zone check.

A body-centred cubic lattice of 2 ``nx``^3 equal particles at density ``rho``,
temperature ``temperature`` and mass fractions ``composition`` (the simple cubic lattice
is unstable in SPH: its transverse zig-zag mode at the grid's Nyquist wavenumber grew
from round-off by e every ~2e-3 s at the defaults, with either kernel, eta 1.0-1.5 and
grad-h on or off; the bcc lattice's kinetic energy stayed at round-off), with the full
hydrodynamics on (continuity, pressure, viscosity) and nuclear burning with screening and thermal neutrino
losses (``physics/burning``).  Nothing should move: every particle must follow the
isochoric one-zone runaway, which ``solutions.onezone`` integrates independently with
pynucastro's rates, screening and neutrino losses.  The run stops when the hottest
particle reaches ``stop_temperature``; ``t_runaway`` is that crossing, interpolated in
ln T between the last two steps.  The box's side only sets the particle spacing, so the
sound-crossing (Courant) step: 1e7 cm with nx = 8 gives dt_Courant ~ 2e-4 s at the
defaults.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..io.gadget import SnapshotUnits
from ..params import COMMON, ParameterError, Param
from ..particles.particle_set import Domain, ParticleSet
from ..physics.burning.source import CompositionError, NuclearBurning
from ..physics.density import consistent_density
from ..physics.eos.stellar import StellarEOS
from ..physics.eos.stellar.composition import Composition
from .base import Scene, SceneSetup, make_physics

BURNING_PARAMS = {
    "screening": Param("chugunov_2007", str, "", "plasma screening of the rates (Chugunov et al. 2007, "
                       "screen5, or none)", choices=("chugunov_2007", "screen5", "none")),
    "neutrinos": Param(True, bool, "", "thermal neutrino losses (Itoh et al. 1996, as sneut5)"),
    "max_dlnT": Param(0.005, float, "", "largest fractional temperature change per step (|dT/dt| dt <= "
                      "max_dlnT T: resolves the runaway's timing)", positive=True, maximum=0.5),
    "burn_theta": Param(0.5, float, "", "the burn's weight of the step's end: 1/2 trapezoidal (second order in "
                        "the runaway's timing), 1 backward Euler (L-stable, first order)", minimum=0.5, maximum=1.0),
    "burn_min_temperature": Param(1e8, float, "K", "particles colder than this at a step's start neither burn "
                                  "nor lose neutrinos over it (at 1e8 K: eps_nuc <= 3e-6, eps_nu <= 30 erg/g/s)",
                                  positive=True),
    "stop_temperature": Param(1e9, float, "K", "the run ends when the hottest particle reaches this "
                              "temperature (the runaway)", positive=True),
    "coulomb": Param(True, bool, "", "Coulomb (ion-ion) correction of the stellar EOS"),
}
NETWORK_TO_EOS = {"p": "H1", "he4": "He4", "c12": "C12", "o16": "O16", "ne20": "Ne20", "na23": "Na23",
                  "mg24": "Mg24"}


def make_burning(values) -> NuclearBurning:
    return NuclearBurning(screening=values["screening"], neutrinos=values["neutrinos"], max_dlnT=values["max_dlnT"],
                          theta=values["burn_theta"], min_temperature=values["burn_min_temperature"])


def parse_composition(burning: NuclearBurning, spec: str) -> np.ndarray:
    """Mass fractions of 'C12:0.5,O16:0.5' in the network's species order (ParameterError)."""
    try:
        return burning.mass_fractions(spec)
    except CompositionError as err:
        raise ParameterError(f"parameter 'composition': {err}") from None


def eos_of(burning: NuclearBurning, xmass: np.ndarray, coulomb: bool) -> StellarEOS:
    """The stellar EOS whose own composition is ``xmass`` (the particles' Y_e, abar follow
    their burning)."""
    fracs = {NETWORK_TO_EOS[s]: float(x) for s, x in zip(burning.species, xmass) if x > 0}
    return StellarEOS(Composition(fracs), coulomb=coulomb)


class BurnBox(Scene):
    name = "burn_box"
    description = "uniform periodic box of C/O matter at rest running away by carbon burning, against the one-zone burn"
    physics_terms = ("continuity", "pressure", "viscosity", "burning")
    implicit_advice = ("implicit K = 1000: 2.4-72x faster than explicit (128 particles, 7e8-8e8 K), t_runaway "
                       "within 0.3 % of the one-zone burn (explicit within 1e-4); the burning's max_dlnT sets most "
                       "steps")
    params = {
        # nx >= 4: with bcc's 2 nx^3 particles, 2h = 1.9 eta/1.2 side/nx stays below half the box (the
        # minimum-image pair search's limit; at nx = 3 implicit Newton failed, its pairs double-counted)
        "nx": Param(8, int, "particles", "lattice cells per side (at least 4)", minimum=4),
        "lattice": Param("bcc", str, "", "particle lattice: body-centred cubic (2 nx^3 particles) or simple "
                         "cubic (nx^3)", choices=("bcc", "cubic")),
        "rho": Param(2.6e9, float, "g/cm^3", "density", positive=True),
        "temperature": Param(7e8, float, "K", "initial temperature", positive=True),
        "composition": Param("C12:0.5,O16:0.5", str, "", "initial mass fractions of the network's nuclides "
                             "(p, he4, c12, o16, ne20, na23, mg24), e.g. 'C12:0.5,O16:0.5'"),
        "box_size": Param(1e7, float, "cm", "side of the periodic box (sets only the Courant step)", positive=True),
        **BURNING_PARAMS,
        "t_end": Param(1e4, float, "s", "end time, if the runaway has not stopped the run before", positive=True),
        "snap_dt": Param(1e3, float, "s", "simulated time between snapshots", positive=True),
        "solver_preset": replace(COMMON["solver_preset"], default="direct"),
    }

    def validate(self, values) -> None:
        parse_composition(make_burning(values), values["composition"])
        if values["stop_temperature"] <= values["temperature"]:
            raise ParameterError(f"parameter 'stop_temperature' = {values['stop_temperature']:g} must exceed "
                                 f"'temperature' = {values['temperature']:g}")

    def build(self, values) -> SceneSetup:
        nx, side = values["nx"], values["box_size"]
        burning = make_burning(values)
        xmass = parse_composition(burning, values["composition"])
        eos = eos_of(burning, xmass, values["coulomb"])
        domain = Domain.periodic_box(3, -0.5 * side, 0.5 * side)
        pos = lattice_positions(values["lattice"], nx, side)
        n = len(pos)
        mass = np.full(n, values["rho"] * side**3 / n)
        hydro = make_physics(values, 3, domain, self.physics_terms, eos)
        physics = replace(hydro, burning=burning)
        spacing = side / n ** (1.0 / 3.0)
        rho, h = consistent_density(pos, mass, np.full(n, values["eta"] * spacing), physics.kernel, values["eta"],
                                    domain.box_lengths(), domain.lo)
        scale = values["rho"] / np.mean(rho)  # SPH's density of the lattice is rho exactly (h keeps m / rho)
        mass, rho = mass * scale, rho * scale
        u = eos.energy(rho, np.full(n, values["temperature"]))
        x = np.tile(xmass, (n, 1))
        ye, abar, _ = burning.moments(x)
        particles = ParticleSet(pos, np.zeros_like(pos), mass, u, rho, h, ye=ye, abar=abar, xmass=x)
        return SceneSetup(particles, domain, physics, SnapshotUnits.cgs(), data={"xmass0": xmass})

    # -- per step -------------------------------------------------------------------
    def _temperature(self, setup, p) -> np.ndarray:
        return setup.physics.eos_state(p).temperature

    def stop_reason(self, setup, p, t, values) -> str:
        t_max = float(np.max(self._temperature(setup, p)))
        if t_max >= values["stop_temperature"]:
            return f"hottest particle at T = {t_max:.4g} K >= stop_temperature = {values['stop_temperature']:.4g} K"
        return ""

    def diagnostics(self, setup, p, t, values) -> dict[str, float]:
        temp = self._temperature(setup, p)
        species = setup.physics.burning.species
        out = {"T_max": float(temp.max()), "T_min": float(temp.min()), "rho_max": float(p.rho.max()),
               "rho_min": float(p.rho.min())}
        out.update({f"X_{s}": float(np.mean(p.xmass[:, k])) for k, s in enumerate(species)})
        return out

    def summary(self, setup, p, t, series, values) -> dict[str, float]:
        species = setup.physics.burning.species
        out = {"t_runaway": runaway_time(series["t"], series["T_max"], values["stop_temperature"]),
               "T_spread_final": float(series["T_max"][-1] / series["T_min"][-1] - 1.0),
               "rho_spread_max": float(np.max(series["rho_max"] / series["rho_min"]) - 1.0),
               "v_max_final": float(np.max(np.linalg.norm(p.vel, axis=1)))}
        out.update({f"X_{s}_final": float(np.mean(p.xmass[:, k])) for k, s in enumerate(species)})
        out["X_spread_final"] = float(np.max(np.ptp(p.xmass, axis=0)))
        out.update(energy_bookkeeping(series))
        out.update(onezone_reference(setup, values, out))
        return out


def lattice_positions(kind: str, nx: int, side: float) -> np.ndarray:
    """Particle positions in the periodic cube [-side/2, side/2)^3: a simple cubic lattice
    of nx^3, or body-centred cubic (two interleaved cubic lattices, 2 nx^3)."""
    axis = side * (-0.5 + (np.arange(nx) + 0.5) / nx)
    pos = np.stack([g.ravel() for g in np.meshgrid(axis, axis, axis, indexing="ij")], axis=1)
    if kind == "bcc":
        shifted = pos + 0.5 * side / nx
        shifted[shifted >= 0.5 * side] -= side
        pos = np.concatenate([pos, shifted])
    return pos


def runaway_time(t: np.ndarray, t_max: np.ndarray, stop: float) -> float:
    """The time the hottest particle reached ``stop``, interpolated in ln T between the
    last step below and the first at or above (nan if it never did)."""
    above = np.nonzero(t_max >= stop)[0]
    if not len(above) or above[0] == 0:
        return float("nan")
    k = above[0]
    w = np.log(stop / t_max[k - 1]) / np.log(t_max[k] / t_max[k - 1])
    return float(t[k - 1] + w * (t[k] - t[k - 1]))


def energy_bookkeeping(series) -> dict[str, float]:
    """E_nuc released, E_nu lost (erg) and the drift of E_tot - E_nuc + E_nu relative to E_nuc."""
    e_nuc, e_nu = series["e_nuc"], series["e_nu"]
    drift = series["e_tot"] - series["e_tot"][0] - e_nuc + e_nu
    scale = max(abs(float(e_nuc[-1])), 1e-300)
    return {"E_nuc": float(e_nuc[-1]), "E_nu": float(e_nu[-1]),
            "energy_bookkeeping_error": float(np.max(np.abs(drift)) / scale)}


def onezone_reference(setup, values, run: dict) -> dict[str, float]:
    """pynucastro's one-zone runaway time and final mass fractions at the box's start
    (nan where pynucastro is not installed)."""
    from .solutions import onezone
    species = setup.physics.burning.species
    nan = float("nan")
    if not onezone.available():
        return {"t_runaway_onezone": nan}
    ref = onezone.onezone_runaway(values["rho"], values["temperature"], setup.data["xmass0"], setup.physics.eos,
                                  t_stop=values["stop_temperature"], screening=values["screening"],
                                  neutrinos=values["neutrinos"], t_max=values["t_end"])
    out = {"t_runaway_onezone": ref.t_runaway, "t_runaway_rel_error": run["t_runaway"] / ref.t_runaway - 1.0}
    final = ref.xmass[-1]
    out.update({f"X_{s}_onezone": float(final[k]) for k, s in enumerate(species)})
    out["X_max_error"] = float(max(abs(run[f"X_{s}_final"] - final[k]) for k, s in enumerate(species)))
    return out
