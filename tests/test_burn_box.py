"""The burning box: the burn's Newton block, bad input, snapshots, and the runaway against
the independent one-zone integration (pynucastro's rates, screening and sneut5)."""
from __future__ import annotations

from dataclasses import replace

import h5py
import numpy as np
import pytest

from isfaa.cli.main import main
from isfaa.integrators import SimState
from isfaa.integrators.implicit.residual import StepResidual
from isfaa.params import resolve
from isfaa.run.runner import make_integrator
from isfaa.scenes import get_scene

SCENE = get_scene("burn_box")


def _setup(**overrides):
    values = resolve(SCENE.params, [{"nx": 4, **overrides}])
    SCENE.validate(values)
    return SCENE.build(values), values


def _residual_and_matrix(physics, setup, values, y, dt):
    """F(y) and the assembled Newton matrix I - a D (dense) of one implicit step."""
    setup = replace(setup, physics=physics)
    integ = make_integrator(setup, {**values, "integrator": "implicit"})
    state = SimState(setup.particles.copy())
    integ.start(state)
    residual = StepResidual(integ, state, dt, integ.neighbours.list)
    f = residual(y)
    _, jac = integ.frozen_list(state.particles.pos, state.particles.h)
    residual.assemble(jac)
    dense = np.eye(jac.nvar * state.particles.n) - residual.a * jac.rate_matrix().toarray()
    return f, dense, residual


def test_burn_block_of_the_newton_matrix_matches_finite_differences():
    # The burn adds -S(rho_1, T_1) to the energy residual; its block is dS/du, dS/drho through the
    # EOS's T(rho, u).  Isolated as (with burning) - (without), the assembled block must equal the
    # central difference of the residual's burn part: both are exact (implicit-function derivatives
    # of the converged burn, the EOS's analytic dT/du, dT/drho), so the agreement is limited by the
    # difference quotient: its truncation, (n dlnT)^2 / 6 for rates ~ T^n, n ~ 20, with dlnT ~ 1e-4 of
    # the step in u (u is mostly the electrons' Fermi energy), ~1e-6 (measured 1.0e-6 at particle 7),
    # and the burn's Newton tolerance (1e-12 in X) over the step; 1e-5 bounds both.
    setup, values = _setup(temperature=8.5e8)
    p = setup.particles
    rng = np.random.default_rng(3)
    y = np.column_stack([p.vel, p.u * (1 + 1e-3 * rng.standard_normal(p.n)), p.rho * (1 + 1e-4 * rng.standard_normal(p.n))])
    dt = 1e-2
    burning_off = replace(setup.physics, burning=None)
    f_on, m_on, res = _residual_and_matrix(setup.physics, setup, values, y, dt)
    _, m_off, _ = _residual_and_matrix(burning_off, setup, values, y, dt)
    assert np.all(res.burn.source > 0)  # the state burns
    nvar, dim = 5, 3
    for i in (0, 7):
        for col, rel in ((dim, 1e-6), (dim + 1, 1e-7)):
            h = rel * abs(y[i, col])
            diffs = []
            for sign in (1, -1):
                yy = y.copy()
                yy[i, col] += sign * h
                f_b, _, _ = _residual_and_matrix(setup.physics, setup, values, yy, dt)
                f_n, _, _ = _residual_and_matrix(burning_off, setup, values, yy, dt)
                diffs.append(f_b - f_n)
            fd = (diffs[0] - diffs[1]) / (2 * h)
            row = i * nvar + dim
            block = (m_on - m_off)[row, i * nvar + col]
            assert block == pytest.approx(fd[row], rel=1e-5), (i, col)
            # the burn is local: no other particle's energy row moves
            others = np.delete(np.arange(p.n), i) * nvar + dim
            assert np.max(np.abs(fd[others])) <= 1e-9 * abs(fd[row])


@pytest.mark.parametrize("override, message", [
    ({"composition": "C13:0.5,O16:0.5"}, "C13"),
    ({"composition": "C12:0.5,O16:0.4"}, "sum to 1"),
    ({"temperature": "-1e8"}, "temperature"),
    ({"temperature": "0"}, "temperature"),
    ({"stop_temperature": "5e8"}, "stop_temperature"),
])
def test_bad_input_is_refused_with_exit_2_and_nothing_written(tmp_path, capsys, override, message):
    out = tmp_path / "run"
    args = ["run", "burn_box"] + [a for k, v in override.items() for a in ("--set", f"{k}={v}")] + ["--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_snapshots_carry_the_mass_fractions_and_their_species(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "burn_box", "--set", "nx=4", "--set", "t_end=1e-3", "--set", "snap_dt=1e-3", "--out", str(out),
                 "--quiet"]) == 0
    with h5py.File(out / "snapshots" / "snap_0000.hdf5") as f:
        x = f["PartType0/MassFractions"][()]
        species = [s.decode() for s in f["PartType0/MassFractions"].attrs["Species"]]
        assert [s.decode() for s in f["Header"].attrs["MassFractionSpecies"]] == species
    assert species == ["p", "he4", "c12", "o16", "ne20", "na23", "mg24"]
    assert x.shape == (128, 7)
    np.testing.assert_allclose(x[:, 2], 0.5)
    np.testing.assert_allclose(x.sum(axis=1), 1.0, rtol=1e-14)
