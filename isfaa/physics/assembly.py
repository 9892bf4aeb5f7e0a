"""Assembly of the enabled physics into rates (drho/dt, dv/dt, du/dt).

A scene lists the terms it needs; only those run.  Pair terms share one frozen
neighbour list and one array of kernel-gradient factors; a scene with no pair terms
builds no neighbour list and evaluates no EOS.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..kernels.kernel import Kernel
from ..particles.particle_set import ParticleSet
from ..timing import Timers
from .eos.base import EOS, EOSState
from .jacobian import add_omega_chain_rule
from .pairs import gradient_factors, omega_derivatives


@dataclass
class Rates:
    """Time derivatives per particle, plus what the time-step control needs."""

    drho: np.ndarray
    acc: np.ndarray
    du: np.ndarray
    max_mu: np.ndarray     # max viscous |mu_ij| per particle (Monaghan time-step term)
    potential: np.ndarray  # gravitational potential per unit mass (0 without gravity)
    div_v: np.ndarray | None = None   # SPH velocity divergence and |curl|, when a viscosity
    curl_v: np.ndarray | None = None  # switch needs them (isfaa.physics.terms.viscosity_switch)
    diffusivity: np.ndarray | None = None  # thermal diffusivity per particle, with heat conduction

    @classmethod
    def zeros(cls, n: int, dim: int) -> "Rates":
        return cls(np.zeros(n), np.zeros((n, dim)), np.zeros(n), np.zeros(n), np.zeros(n))


@dataclass
class RateContext:
    """What the pair terms read: particles, pair list, kernel-gradient factors, EOS state."""

    particles: ParticleSet
    offsets: np.ndarray
    indices: np.ndarray
    grad_own: np.ndarray | None
    grad_nbr: np.ndarray | None
    omega: np.ndarray | None
    periods: np.ndarray
    eos_state: EOSState | None
    kernel: Kernel
    h_from_rho: bool = False  # h = eta (m/rho)^(1/d) follows the evolved density (Jacobian chain rule)
    omega_derivs: tuple | None = None  # (dOmega/drho, dOmega/dr per pair) while a Jacobian is assembled
    omega_coef: np.ndarray | None = None  # d rate_i / d Omega_i (n, nvar), the terms' sum, then
    #                                       (``add_omega_chain_rule``) times the derivatives above
    record_switch: bool = True  # rates carry div v, curl v for a viscosity switch (see ``evaluate``)
    gravity_plan: object | None = None  # a tree walk frozen over an implicit step (``TreeGravity.freeze``)
    gravity_acc: np.ndarray | None = None  # gravity's pull at this state, once evaluated (its Jacobian reads it)


@dataclass(frozen=True)
class Physics:
    """The physics a scene switched on.

    ``pair_terms``: SPH terms over neighbour pairs (continuity, pressure, viscosity);
    ``gravity``: None or an object with ``add(ctx, rates)``; ``burning``: None or a
    ``NuclearBurning`` (``physics/burning``), a per-particle source the integrators take
    over whole steps (not a rate term: ``evaluate`` leaves it out).
    """

    kernel: Kernel
    periods: np.ndarray
    eos: EOS | None = None
    pair_terms: tuple = ()
    gravity: object | None = None
    grad_h: bool = True  # Omega correction (Springel & Hernquist 2002); False: Omega = 1
    burning: object | None = None
    names: tuple = field(init=False)

    def __post_init__(self) -> None:
        if any(t.needs_eos for t in self.pair_terms) and self.eos is None:
            raise ValueError("pressure and viscosity terms need an equation of state")
        if self.burning is not None and self.eos is None:
            raise ValueError("nuclear burning needs an equation of state with a temperature")
        names = (tuple(t.name for t in self.pair_terms) + (("gravity",) if self.gravity else ())
                 + (("burning",) if self.burning is not None else ()))
        object.__setattr__(self, "names", names)

    @property
    def needs_pairs(self) -> bool:
        return bool(self.pair_terms)

    @property
    def viscosity_switch(self):
        """The per-particle alpha switch of the viscosity term, or None."""
        for term in self.pair_terms:
            if getattr(term, "alpha_switch", None) is not None:
                return term.alpha_switch
        return None

    @property
    def propagates_sound(self) -> bool:
        """Whether sound waves are modelled (a pressure or viscosity term): only then does the
        sound speed limit an explicit step (a scene of heat conduction alone, on particles
        held still, is limited by its diffusion time instead)."""
        return any(t.name in ("pressure", "viscosity") for t in self.pair_terms)

    @property
    def evolves_density(self) -> bool:
        return any(t.name == "continuity" for t in self.pair_terms)

    def eos_state(self, p: ParticleSet, idx=slice(None), t_guess=None) -> EOSState | None:
        """EOS state of the particles ``idx`` (default all), with their own composition
        where they carry one (an EOS that takes it: StellarEOS).  ``t_guess``: temperatures
        near the answer (e.g. the previous step's, per particle of ``p``), for an EOS that
        inverts u(rho, T) (``takes_temperature_guess``): it starts the search there; the
        result is the same, found sooner (stellar EOS: 24.5 -> 18.4 ms per 1e5 states)."""
        if self.eos is None:
            return None
        kw = {}
        if p.ye is not None:
            kw = {"ye": p.ye[idx], "abar": p.abar[idx]}
        if (t_guess is not None and getattr(self.eos, "takes_temperature_guess", False)
                and len(t_guess) == p.n):
            kw["t_guess"] = t_guess[idx]
        return self.eos.state(p.rho[idx], p.u[idx], **kw)

    def context(self, p: ParticleSet, neighbours, timers: Timers, t_guess=None,
                record_switch: bool = True, gravity_plan=None) -> RateContext:
        """EOS state, kernel-gradient factors and pair list at the state ``p``."""
        state, grads = None, (None, None, None)
        if self.pair_terms and self.eos is not None:
            with timers.section("eos"):
                state = self.eos_state(p, t_guess=t_guess)
        if neighbours is not None:
            with timers.section("kernel_gradients"):
                grads = gradient_factors(p.pos, p.mass, p.rho, p.h, neighbours.offsets, neighbours.indices,
                                         self.periods, self.kernel.kind, self.kernel.sigma, self.grad_h)
        offsets = None if neighbours is None else neighbours.offsets
        indices = None if neighbours is None else neighbours.indices
        return RateContext(p, offsets, indices, *grads, self.periods, state, self.kernel, self.evolves_density,
                           record_switch=record_switch, gravity_plan=gravity_plan)

    def add_jacobian(self, ctx: RateContext, jac, dxdv: float, timers: Timers) -> None:
        """Add every enabled term's d f/d y blocks (``dxdv`` = d r/d v over the step).
        With grad-h on, the terms also add their d rate_i / d Omega_i to ``ctx.omega_coef``,
        which is then chained once with Omega_i's own derivatives (``pairs.omega_derivatives``,
        ``jacobian.add_omega_chain_rule``; the dependence of a_i on Omega_j through the
        positions of j's other neighbours lies outside the first-ring pattern and is left out)."""
        ctx.omega_derivs = ctx.omega_coef = None
        if self.grad_h and ctx.omega is not None:
            p, k = ctx.particles, self.kernel
            with timers.section("jacobian_omega"):
                ctx.omega_derivs = omega_derivatives(p.pos, p.mass, p.rho, p.h, ctx.omega, ctx.offsets,
                                                     ctx.indices, ctx.periods, k.kind, k.sigma, ctx.h_from_rho)
                ctx.omega_coef = np.zeros((p.n, jac.nvar))
        for term in self.pair_terms + ((self.gravity,) if self.gravity is not None else ()):
            with timers.section(f"jacobian_{term.name}"):
                term.add_jacobian(ctx, jac, dxdv)
        if ctx.omega_derivs is not None:
            with timers.section("jacobian_omega"):
                add_omega_chain_rule(ctx.omega_coef, *ctx.omega_derivs, ctx.offsets, dxdv, jac.blocks,
                                     jac.diag_slot, jac.pair_slot)

    def evaluate(self, p: ParticleSet, neighbours, timers: Timers, t_guess=None,
                 record_switch: bool = True, gravity_plan=None) -> tuple[Rates, RateContext]:
        """All enabled terms at the state ``p``, and the context they read (reusable for
        the Jacobian at the same state).  ``neighbours`` may be None without pair terms;
        ``t_guess``: see ``eos_state``; ``record_switch=False`` skips div v and curl v for a
        viscosity switch (one pass over the pairs), which only the step's final rates need
        (Newton's trial states do not); ``gravity_plan``: a tree walk frozen over the
        implicit step (``freeze_gravity``), else gravity is evaluated afresh."""
        rates = Rates.zeros(p.n, p.dim)
        ctx = self.context(p, neighbours if self.pair_terms else None, timers, t_guess, record_switch, gravity_plan)
        for term in self.pair_terms:
            with timers.section(term.name):
                term.add(ctx, rates)
        if self.gravity is not None:
            with timers.section("gravity"):
                self.gravity.add(ctx, rates)
        if neighbours is not None and not self.pair_terms:
            ctx = self.context(p, neighbours, timers)  # pair list for a Jacobian (implicit)
        return rates, ctx

    def record_switch_inputs(self, ctx: RateContext, rates: Rates, timers: Timers) -> None:
        """What ``evaluate`` with ``record_switch`` adds to rates evaluated without it (div v and
        curl v for a viscosity switch), from their context: the rest is the same."""
        for term in self.pair_terms:
            if hasattr(term, "record_switch_inputs"):
                with timers.section(term.name):
                    term.record_switch_inputs(ctx, rates)

    def freeze_gravity(self, p: ParticleSet, timers: Timers):
        """A gravity walk frozen at the state ``p`` (None where gravity has no tree), which
        keeps an implicit step's residual smooth in the positions (``tree_plan``)."""
        if self.gravity is None or not hasattr(self.gravity, "freeze"):
            return None
        with timers.section("gravity"):
            return self.gravity.freeze(p.pos, p.mass, self.gravity.softening_lengths(p))

    def rates(self, p: ParticleSet, neighbours, timers: Timers, t_guess=None) -> tuple[Rates, EOSState | None]:
        """Rates and EOS state at ``p`` (see ``evaluate``)."""
        rates, ctx = self.evaluate(p, neighbours, timers, t_guess)
        return rates, ctx.eos_state
