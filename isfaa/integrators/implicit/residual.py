"""The residual of one implicit step and the scales Newton measures it by.

For the unknowns y = (v, u, rho) of every particle (u, or its thermal part with
``energy="thermal"``: ``energy.py``) and the positions eliminated by x_1 = x_0 + c_x + a v_1,
    F(y_1) = y_1 - y_0 - c_y - a f(x_1, y_1),
with the scheme's weight a and known parts c (``schemes.py``).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ...neighbours.cell_list import NeighbourList
from ...particles.particle_set import Domain, ParticleSet
from ...physics.density import smoothing_length
from ...physics.jacobian import BlockJacobian
from ..state import NumericalInstability, SimState, check_state, previous_temperature
from .schemes import StepForm

if TYPE_CHECKING:
    from .theta import ImplicitTheta


class StepResidual:
    """F(y) = y - y0 - c_y - a f(x) of the step of length dt from ``state`` over the frozen
    pair list ``nl`` (y flat or (n, d + 2)), x = x0 + c_x + a v, with the weight a and known
    parts c of ``form`` (default: the integrator's ``step_form``), in the integrator's
    unknowns (``energy``: u or its thermal part, ``energy.py``; ``y0`` at the start); keeps the last
    evaluation's unknowns ``y``, trial state ``q``, ``rates``, context ``ctx`` (what the
    Jacobian and the step's end read) and residual ``f``.  The last ``MEMO`` evaluations
    are returned again for the same y (so the start candidate that wins, and the solution
    the line search accepted, are not evaluated twice).
    ``final=True`` also records a viscosity switch's div v (only the solution needs it).
    Tree gravity is walked with the interaction lists frozen at the step's start
    (``Physics.freeze_gravity``): a fresh walk jumps where nodes cross their opening
    radius, ~1000x Newton's tolerance at N = 1e4."""

    MEMO = 2

    def __init__(self, integ: ImplicitTheta, state: SimState, dt: float, nl: NeighbourList,
                 form: StepForm | None = None) -> None:
        p0 = state.particles
        form = integ.step_form(state, dt) if form is None else form
        self.integ, self.p0, self.nl = integ, p0, nl
        self.a, self.t_end = form.a, state.time + dt
        self.t_guess = previous_temperature(state)  # every trial state's T inversion starts at T(y0)
        self.energy = integ.energy_variable(p0)
        self.y0 = self.energy.pack(pack_state(p0))
        self.explicit_part = self.y0 + form.known_y
        self.drift0 = p0.pos + form.known_x
        self.gravity_plan = integ.physics.freeze_gravity(p0, integ.timers)  # smooth in the positions
        self.dt, self.burning = dt, integ.physics.burning
        self.burn_start = None  # the burn's known parts from the step's start
        if self.burning is not None:
            with integ.timers.section("burning"):
                self.burn_start = self.burning.start(p0.xmass, p0.rho, state.eos_state.temperature, dt)
        self.y = self.q = self.rates = self.ctx = self.f = self.burn = None
        self._memo: list[tuple] = []  # (y, q, rates, ctx, f, burn) of the last evaluations, newest last

    def __call__(self, y: np.ndarray, final: bool = False) -> np.ndarray:
        y = y.reshape(self.explicit_part.shape)
        integ = self.integ
        if self._recall(y):
            if final:
                integ.physics.record_switch_inputs(self.ctx, self.rates, integ.timers)
            return self.f.copy()
        q = trial_state(self.p0, self.drift0, y, self.a, self.energy, integ.domain, integ.eta,
                        integ.physics.evolves_density)
        check_state(q, self.t_end)
        rates, ctx = integ.evaluate(q, self.nl, self.t_guess, record_switch=final, gravity_plan=self.gravity_plan)
        f = y - self.explicit_part - self.a * self.energy.rates(pack_rates(rates), q.rho)
        burn = None
        if self.burning is not None:
            with integ.timers.section("burning"):
                burn = self._burn(q, ctx)
            f[:, q.dim] -= burn.source  # the step's nuclear heat less neutrino losses (erg/g)
        self._memo.append((y.copy(), q, rates, ctx, f.ravel(), burn))
        del self._memo[:-self.MEMO]
        self.y, self.q, self.rates, self.ctx, self.f, self.burn = self._memo[-1]
        return self.f.copy()

    def _burn(self, q: ParticleSet, ctx):
        """The step's burn at the trial state ``q`` (``physics/burning/burn.py``); ``q`` takes
        the end composition (its EOS keeps the step's starting Y_e and abar)."""
        if ctx.eos_state is None:
            ctx.eos_state = self.integ.physics.eos_state(q, t_guess=self.t_guess)
        try:
            # Newton's burn starts at the last trial state's composition (the outer iterates are close)
            burn = self.burning.step(self.burn_start, q.rho, ctx.eos_state.temperature, derivatives=False,
                                     guess=self.burn)
        except FloatingPointError as err:
            raise NumericalInstability(str(err)) from None
        q.xmass = burn.xmass
        return burn

    def assemble(self, jac: BlockJacobian) -> None:
        """Fill ``jac`` with d f / d y in the unknowns, at the last evaluation's state (the
        Newton matrix is then ``jac.newton_system(a)``)."""
        jac.zero()
        self.integ.physics.add_jacobian(self.ctx, jac, self.a, self.integ.timers)
        if self.burn is not None:
            with self.integ.timers.section("burning"):
                self._add_burn_jacobian(jac)
        self.energy.transform_jacobian(jac, self.q.rho, self.rates.drho)

    def _add_burn_jacobian(self, jac: BlockJacobian) -> None:
        """-dS/dy in F's energy row, stored as D += (dS/dy) / a (the Newton matrix is I - a D):
        dS/du = dS/dT dT/du, dS/drho = dS/drho|_T + dS/dT dT/drho|_u."""
        s, iu = self.ctx.eos_state, self.q.dim
        b = self.burning.step(self.burn_start, self.q.rho, s.temperature, guess=self.burn)  # with dS/dT, dS/drho
        diag = jac.diag_slot
        jac.blocks[diag, iu, iu] += b.ds_dt * s.dt_du / self.a
        jac.blocks[diag, iu, iu + 1] += (b.ds_drho + b.ds_dt * s.dt_drho) / self.a

    def _recall(self, y: np.ndarray) -> bool:
        """Make a remembered evaluation at y the current one (True), if there is one."""
        for k, entry in enumerate(self._memo):
            if np.array_equal(entry[0], y):
                self._memo.append(self._memo.pop(k))
                self.y, self.q, self.rates, self.ctx, self.f, self.burn = entry
                return True
        return False


def trial_state(p0: ParticleSet, drift0: np.ndarray, y: np.ndarray, a: float, energy, domain: Domain,
                eta: float, evolves_density: bool) -> ParticleSet:
    """The particles at the unknowns y: x = drift0 + a v (wrapped into ``domain``), u from
    the energy unknown, h = eta (m / rho)^(1/d) where the density evolves."""
    dim = p0.dim
    vel = y[:, :dim]
    pos = drift0 + a * vel
    domain.wrap(pos)
    rho = y[:, dim + 1]
    if not np.all(rho > 0):
        raise NumericalInstability("trial state with non-positive density")
    h = smoothing_length(p0.mass, rho, eta, dim) if evolves_density else p0.h
    return ParticleSet(pos, vel.copy(), p0.mass, energy.energy(y), rho.copy(), h, p0.ids, p0.alpha, p0.div_v,
                       p0.ye, p0.abar, p0.xmass)


def pack_state(p: ParticleSet) -> np.ndarray:
    """(v, u, rho) of the particles, (n, d + 2)."""
    return np.column_stack([p.vel, p.u, p.rho])


def pack_rates(r) -> np.ndarray:
    """(a, du/dt, drho/dt) of the rates, (n, d + 2)."""
    return np.column_stack([r.acc, r.du, r.drho])


def residual_scales(p: ParticleSet, eos_state, f0, dt: float, y0: np.ndarray) -> np.ndarray:
    """Residual scale per unknown: velocity by max(|v|, c_s, |a| dt), the energy unknown (u, or
    its thermal part: column d of the unknowns ``y0``) and rho by their own size, the energy
    floored at 1e-6 max |u|."""
    n, dim = p.n, p.dim
    vmax = float(np.max(np.abs(p.vel))) if n else 0.0
    if eos_state is not None:
        vmax = max(vmax, float(np.max(eos_state.sound_speed)))
    vmax = max(vmax, float(np.max(np.abs(f0.acc))) * dt, 1e-300)
    umax = float(np.max(np.abs(p.u)))
    energy = y0[:, dim]
    u_scale = np.maximum(np.abs(energy), 1e-6 * umax) if umax > 0 else np.ones(n)
    return np.column_stack([np.full((n, dim), vmax), u_scale, p.rho])
