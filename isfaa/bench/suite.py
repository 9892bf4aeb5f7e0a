"""Benchmarks reproducing the engine's reference figures (issue 2, items 1, 2, 3, 5).

Each prints one line per figure.  Reference numbers: Sedov-Taylor R_s = 0.36486 and
PySPH 1.0b2 gas_dynamics.sedov 134 s wall / peak density 3.23 on these 2-core machines
(GUIDE section 5); free-fall tolerances from issue 2.
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

PYSPH_SEDOV_WALL = 134.0  # s, PySPH 1.0b2 sedov 2D, 10,816 particles to t = 0.1 (GUIDE section 5)


def _run(scene: str, sets: dict) -> dict:
    from ..run.runner import plan_run, run_simulation

    with tempfile.TemporaryDirectory() as tmp:
        job = plan_run(scene, [sets], Path(tmp) / "run", force=False)
        rec = run_simulation(job, quiet=True)
    return rec.summary


def bench_sedov() -> None:
    s = _run("sedov", {"nx": 104, "t_end": 0.1, "snap_dt": 0.1})
    print(f"sedov2d nx=104 (10816 particles) t=0.1: shock radius {s['shock_radius']:.5f} vs exact "
          f"{s['shock_radius_exact']:.5f} ({100 * s['shock_radius_rel_error']:+.2f} %), peak density "
          f"{s['peak_density']:.3f} (binned {s['peak_density_binned']:.3f}), L1 density error "
          f"{s['l1_density_error']:.4f}, energy error {s['energy_rel_error']:.2e}")
    print(f"sedov2d wall time {s['wall_time']:.2f} s over {s['steps']} steps "
          f"({1e3 * s['wall_time'] / s['steps']:.2f} ms/step); PySPH 1.0b2: {PYSPH_SEDOV_WALL:.0f} s "
          f"-> speed-up x{PYSPH_SEDOV_WALL / s['wall_time']:.1f}")


def bench_freefall() -> None:
    s = _run("freefall", {"n": 3000})
    print(f"freefall n~3000: max shell error to 0.75 t_c {100 * s['max_shell_error_to_0.75tc']:.3f} % "
          f"(target 1 %), at 0.9 t_c {100 * s['max_shell_error_at_0.9tc']:.3f} % (target 3 %), "
          f"energy error {s['energy_rel_error']:.2e}, wall {s['wall_time']:.2f} s, {s['steps']} steps")


def _random_box(n: int, dim: int, seed: int = 1):
    from ..particles import sort_particles_morton
    from ..particles.particle_set import Domain, ParticleSet

    rng = np.random.default_rng(seed)
    pos = rng.random((n, dim)) - 0.5
    mass = np.full(n, 1.0 / n)
    h = np.full(n, 1.2 * (1.0 / n) ** (1.0 / dim))
    p = ParticleSet(pos, 0.1 * rng.standard_normal((n, dim)), mass, 1.0 + 0.1 * rng.random(n),
                    np.ones(n), h)
    sort_particles_morton(p)
    return p, Domain.periodic_box(dim, -0.5, 0.5)


def _best_of(fn, repeats: int = 3) -> float:
    fn()  # warm-up (numba compile / cache load)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_primitives() -> None:
    from ..kernels import get_kernel
    from ..neighbours import build_neighbour_list
    from ..physics.assembly import Physics
    from ..physics.eos import IdealGas
    from ..physics.terms import ArtificialViscosity, Continuity, PressureForce
    from ..timing import Timers

    n = 100_000
    p, dom = _random_box(n, 3)
    periods = dom.box_lengths()
    t_nb = _best_of(lambda: build_neighbour_list(p.pos, p.h, periods, dom.lo))
    nl = build_neighbour_list(p.pos, p.h, periods, dom.lo)
    print(f"neighbours 3D 1e5 particles ({nl.n_pairs / n:.1f} neighbours each): {t_nb:.3f} s (target 0.2 s)")
    phys = Physics(get_kernel("cubic_spline", 3), periods, IdealGas(5 / 3),
                   (Continuity(), PressureForce(), ArtificialViscosity()))
    t_rates = _best_of(lambda: phys.rates(p, nl, Timers()))
    print(f"hydro rates 3D 1e5 particles (continuity, pressure force + work, viscosity): "
          f"{t_rates:.3f} s (target 0.3 s); with neighbour search {t_rates + t_nb:.3f} s")


def bench_eos() -> None:
    """Stellar EOS (50/50 C/O): 1e5 random states, rho in [1, 1e10] g/cc, T in [1e4, 1e10] K;
    state(rho, u) includes the T(rho, u) inversion.  Target 20 ms each (warm).  Then the
    same with the Coulomb term (rho in [1e2, 1e10])."""
    from ..physics.eos import StellarEOS, composition_from_spec
    from ..physics.eos.stellar.table import load_table

    t0 = time.perf_counter()
    eos = StellarEOS(composition_from_spec("C12:0.5,O16:0.5"))
    t_load = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    n = 100_000
    rho = 10.0 ** rng.uniform(0.0, 10.0, n)
    temp = 10.0 ** rng.uniform(4.0, 10.0, n)
    u = eos.thermo(rho, temp).energy
    t_thermo = _best_of(lambda: eos.thermo(rho, temp), repeats=5)
    t_state = _best_of(lambda: eos.state(rho, u), repeats=5)
    t_guess = _best_of(lambda: eos.state(rho, u, t_guess=temp), repeats=5)
    build = load_table(eos.grid).build_seconds
    print(f"stellar eos 1e5 states: thermo(rho, T) {1e3 * t_thermo:.1f} ms, state(rho, u) "
          f"{1e3 * t_state:.1f} ms ({1e3 * t_guess:.1f} ms with t_guess) (target 20 ms); "
          f"table load {t_load:.2f} s (built once in {build:.1f} s)")
    # with the Coulomb term, over rho in [1e2, 1e10] (below, cold dilute states have P <= 0)
    coul = StellarEOS(composition_from_spec("C12:0.5,O16:0.5"), coulomb=True)
    rho_c = 10.0 ** rng.uniform(2.0, 10.0, n)
    u_c = coul.thermo(rho_c, temp).energy
    t_thermo = _best_of(lambda: coul.thermo(rho_c, temp), repeats=5)
    t_state = _best_of(lambda: coul.state(rho_c, u_c), repeats=5)
    t_guess = _best_of(lambda: coul.state(rho_c, u_c, t_guess=temp), repeats=5)
    print(f"  with coulomb=True (rho 1e2-1e10): thermo {1e3 * t_thermo:.1f} ms, state {1e3 * t_state:.1f} ms "
          f"({1e3 * t_guess:.1f} ms with t_guess)")


def _implicit(name):
    def run():
        from . import implicit

        getattr(implicit, f"bench_{name}")()
    return run


def bench_tree() -> None:
    from .tree import bench_tree as run

    run()


BENCHMARKS = {"sedov": bench_sedov, "freefall": bench_freefall, "primitives": bench_primitives,
              "tree": bench_tree, "eos": bench_eos}
IMPLICIT = {name: _implicit(name) for name in ("speed_accuracy", "implicit_box", "morton")}


def _wd_equilibrium() -> None:
    from .white_dwarf import bench_wd_equilibrium

    bench_wd_equilibrium()


def _wd_accretion() -> None:
    from .white_dwarf import bench_wd_accretion

    bench_wd_accretion()


def _newton_matrix() -> None:
    from .newton_matrix import bench_newton_matrix

    bench_newton_matrix()


def _residual_smoothness() -> None:
    from .residual_smoothness import bench_residual_smoothness

    bench_residual_smoothness()


IMPLICIT["wd_equilibrium"] = _wd_equilibrium
IMPLICIT["residual_smoothness"] = _residual_smoothness
IMPLICIT["newton_matrix"] = _newton_matrix
IMPLICIT["wd_accretion"] = _wd_accretion


def run_benchmarks(names: list[str]) -> int:
    """Run the named benchmarks; none named: the explicit-engine set (the implicit sweeps
    take tens of minutes and are named explicitly)."""
    table = {**BENCHMARKS, **IMPLICIT}
    unknown = [n for n in names if n not in table]
    if unknown:
        raise ValueError(f"unknown benchmark(s) {', '.join(unknown)}; available: {', '.join(table)}")
    for name in names or list(BENCHMARKS):
        table[name]()
    return 0
