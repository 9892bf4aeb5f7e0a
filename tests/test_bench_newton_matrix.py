"""The dense terms of the ``newton_matrix`` bench: the far-field gravity blocks
(``far_field_blocks``, ``with_dense_far_field``), checked against central finite differences
of the point-mass pull, and the grad-h second ring (``add_omega_second_ring``), which with the
first-ring blocks must give the exact Jacobian of the hydro terms."""
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from isfaa.bench.newton_matrix import (add_omega_second_ring, far_field_blocks, right_preconditioned_gmres_history,
                                      with_dense_far_field)
from isfaa.neighbours import build_neighbour_list
from isfaa.physics.assembly import Physics
from isfaa.physics.eos import IdealGas
from isfaa.physics.jacobian import BlockJacobian
from isfaa.physics.terms import ArtificialViscosity, Continuity, PressureForce
from isfaa.timing import Timers

sys.path.insert(0, str(Path(__file__).parent))
from test_jacobian import DXDV, _fd_jacobian, _particles  # noqa: E402  (the Jacobian tests' FD machinery)


def test_gmres_history_is_the_true_minimal_residual():
    """GMRES's k-th residual is min |b - A x| over x in the Krylov space K_k(A M^-1, b) mapped
    by M^-1: checked against that least-squares problem solved densely, for a nonsymmetric
    matrix and a poor (diagonal) preconditioner; an exact preconditioner takes 1 iteration."""
    rng = np.random.default_rng(2)
    n = 30
    a = np.eye(n) * 3 + rng.normal(size=(n, n)) / np.sqrt(n)
    b = rng.normal(size=n)
    m_inv = 1.0 / np.diag(a) * (1 + 0.3 * rng.random(n))
    hist = right_preconditioned_gmres_history(lambda v: a @ v, lambda r: m_inv * r, b, 1e-12, 12)
    am = a * m_inv[None, :]
    krylov = [b]
    for k in range(1, 13):
        q, _ = np.linalg.qr(np.column_stack(krylov))
        coeff = np.linalg.lstsq(am @ q, b, rcond=None)[0]
        assert abs(hist[k - 1] - np.linalg.norm(b - am @ q @ coeff) / np.linalg.norm(b)) < 1e-10
        krylov.append(am @ krylov[-1])
    assert len(right_preconditioned_gmres_history(lambda v: a @ v, lambda r: np.linalg.solve(a, r), b, 1e-10, 5)) == 1


def _pull(pos, mass, g, far):
    """a_i = -G sum_j m_j (x_i - x_j) / |x_i - x_j|^3 over the pairs marked far."""
    d = pos[:, None, :] - pos[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)
    np.fill_diagonal(r2, 1.0)
    w = g * mass[None, :] / (r2 * np.sqrt(r2)) * far
    return -np.einsum("ij,ijk->ik", w, d)


def _list(n, pairs):
    """A symmetric CSR neighbour list (offsets, indices) holding ``pairs``."""
    nb = [[] for _ in range(n)]
    for i, j in pairs:
        nb[i].append(j)
        nb[j].append(i)
    offsets = np.cumsum([0] + [len(x) for x in nb])
    return offsets, np.array([j for x in nb for j in x], dtype=np.int64)


def test_far_blocks_are_the_pull_derivatives_and_skip_listed_pairs():
    rng = np.random.default_rng(4)
    n, g = 12, 2.5
    pos, mass = rng.normal(size=(n, 3)), rng.uniform(0.5, 2.0, n)
    offsets, indices = _list(n, [(0, 1), (2, 5), (3, 4)])
    far = ~np.eye(n, dtype=bool)
    for i in range(n):
        far[i, indices[offsets[i]:offsets[i + 1]]] = False
    t = far_field_blocks(pos, mass, g, offsets, indices)
    h = 1e-6  # central differences: truncation ~h^2 |a'''| ~1e-12, round-off ~1e-16 |a| / h ~1e-10
    for j in (0, 3, 7):
        for b in range(3):
            step = np.zeros_like(pos)
            step[j, b] = h
            da = (_pull(pos + step, mass, g, far) - _pull(pos - step, mass, g, far)) / (2 * h)
            for i in range(n):
                if i != j:  # d a_i / d x_j; the listed pairs (0, 1), (2, 5), (3, 4) give zero blocks
                    assert np.allclose(t[i, j, :, b], da[i], rtol=1e-6, atol=1e-8 * np.abs(t).max())
    assert np.all(t[0, 1] == 0.0) and np.all(t[4, 3] == 0.0) and np.all(t[5, 5] == 0.0)


def test_dense_matrix_adds_the_far_field_to_the_velocity_blocks():
    """F_v,i = ... - theta dt a_i(x_i + theta dt v_i, ...): its v_j column gets
    -(theta dt)^2 T_ij and its own block +(theta dt)^2 sum_j T_ij; u and rho untouched."""
    rng = np.random.default_rng(5)
    n, nvar, g, c = 6, 5, 1.0, 0.3

    class P:
        pass
    p = P()
    p.n, p.dim = n, 3
    p.pos, p.mass = rng.normal(size=(n, 3)), rng.uniform(0.5, 2.0, n)

    class Ctx:
        offsets, indices = _list(n, [(1, 2)])
    a = sp.identity(n * nvar, format="csr")
    dense = with_dense_far_field(a, p, g, Ctx, c)
    t = far_field_blocks(p.pos, p.mass, g, Ctx.offsets, Ctx.indices)
    for i in range(n):
        for j in range(n):
            block = dense[nvar * i:nvar * i + 3, nvar * j:nvar * j + 3]
            want = np.eye(3) + c ** 2 * t[i].sum(axis=0) if i == j else -c ** 2 * t[i, j]
            assert np.allclose(block, want, rtol=1e-12, atol=1e-14)
    mask = np.ones_like(dense, dtype=bool)
    for i in range(n):
        for j in range(n):
            mask[nvar * i:nvar * i + 3, nvar * j:nvar * j + 3] = False
    assert np.array_equal(dense[mask], np.eye(n * nvar)[mask])


def test_first_ring_plus_second_ring_is_the_exact_grad_h_jacobian():
    """test_jacobian measures the first-ring matrix's worst velocity column at 0.06 (3D) with
    grad-h on: the second ring is missing.  With it added the Newton matrix I - theta dt D
    equals the finite-difference one column by column to the FD checks' own accuracy.
    Measured (worst column error over the largest column of theta dt D): first ring alone
    5.9e-3 (2D) and 3.2e-3 (3D); with the second ring 4.2e-9 and 2.6e-10."""
    for dim in (2, 3):
        p, periods, k = _particles(dim, periodic=True)
        nl = build_neighbour_list(p.pos, p.h, periods, np.full(dim, -0.5), skin=0.3, sort_rows=True)
        nvar = dim + 2
        phys = Physics(k, periods, IdealGas(5 / 3), (Continuity(), PressureForce(), ArtificialViscosity()), None,
                       grad_h=True)
        jac = BlockJacobian.from_pairs(nl.offsets, nl.indices, nvar)
        _, ctx = phys.evaluate(p, nl, Timers())
        phys.add_jacobian(ctx, jac, DXDV, Timers())
        eye = np.eye(p.n * nvar)
        first = eye - DXDV * jac.rate_matrix().toarray()
        full = first.copy()
        add_omega_second_ring(full, p.pos, p.mass, p.rho, ctx.eos_state.pressure, ctx.omega, ctx.grad_nbr,
                              ctx.omega_derivs[1], nl.offsets, nl.indices, np.asarray(periods, dtype=float), DXDV, nvar)
        exact = eye - DXDV * _fd_jacobian(phys, p, nl, DXDV)
        d_first = np.linalg.norm(first - exact, axis=0) / np.linalg.norm(exact - eye, axis=0).max()
        d_full = np.linalg.norm(full - exact, axis=0) / np.linalg.norm(exact - eye, axis=0).max()
        assert d_first.max() > 1e-3, f"{dim}D: the first ring alone should miss the second ({d_first.max():.1e})"
        assert d_full.max() < 1e-6, f"{dim}D: worst column {d_full.max():.1e} with the second ring"


def test_deflation_coarse_space_and_adef1():
    """The coarse space is orthonormal and holds a uniform translation and the homologous
    radial field exactly (the B-splines sum to one); A-DEF1 solves a right-hand side in
    A Z exactly (coarse solve exact, fine residual zero), and with Z the span of A's
    eigenvectors of smallest eigenvalue GMRES needs one iteration less per deflated
    outlier."""
    from isfaa.bench.deflation import adef1, coarse_space
    rng = np.random.default_rng(5)
    n = 200
    pos = rng.normal(size=(n, 3))
    mass = np.full(n, 1.0)
    z = coarse_space(pos, mass, radial=5, degree=1)
    np.testing.assert_allclose(z.T @ z, np.eye(z.shape[1]), atol=1e-12)
    x = pos - pos.mean(axis=0)
    for field in (np.tile([1.0, 0, 0, 0, 0], n), np.column_stack([x, np.zeros((n, 2))]).ravel()):
        left = field - z @ (z.T @ field)
        assert np.linalg.norm(left) < 1e-10 * np.linalg.norm(field)
    size = 5 * n
    a = np.eye(size) + 0.1 * rng.normal(size=(size, size)) / np.sqrt(size)
    az = a @ z
    pc = adef1(z, az, lambda r: r)  # identity as the fine level
    c = rng.normal(size=z.shape[1])
    np.testing.assert_allclose(pc(az @ c), z @ c, atol=1e-10)
    # a symmetric A with 6 outlying small eigenvalues: deflating their eigenvectors removes them
    q, _ = np.linalg.qr(rng.normal(size=(size, size)))
    lam = np.r_[np.full(6, 1e-3) * np.arange(1, 7), 1 + rng.random(size - 6)]
    s = (q * lam) @ q.T
    b = rng.normal(size=size)
    plain = right_preconditioned_gmres_history(lambda v: s @ v, lambda r: r, b, 1e-8, 100)
    zq = q[:, :6]
    deflated = right_preconditioned_gmres_history(lambda v: s @ v, adef1(zq, s @ zq, lambda r: r), b, 1e-8, 100)
    assert len(deflated) <= len(plain) - 5


def test_line_profile_finds_where_the_residual_leaves_its_linear_model():
    """F(y) = y + c y^2 (componentwise, scale 1) from y0 with the exact Newton direction
    d = -F / (1 + 2 c y0): |F(y0 + lambda d)| departs from |F + lambda J d| = (1 - lambda)
    |F| by exactly c lambda^2 d^2, so the largest lambda within 1 % is the first halving where
    c lambda^2 d^2 <= 0.01 (1 - lambda) |F|; with c = 0 it is lambda = 1."""
    from isfaa.bench.newton_matrix import largest_linear_lambda, line_profile
    y0 = np.full(4, 1.0)
    scale = np.ones(4)
    for c, expect in ((0.0, 1.0), (30.0, None)):
        f0 = y0 + c * y0 ** 2
        jd = -f0
        d = jd / (1 + 2 * c * y0)
        rows = line_profile(lambda y, c=c: y + c * y ** 2, y0, f0, scale, d, jd)
        assert rows[0][0] == 1.0 and len(rows) == 13
        for lam, actual, model in rows:
            assert model == pytest.approx(1 - lam)
            exact = np.abs(f0 + lam * jd + c * (lam * d) ** 2)[0] / f0[0]
            assert actual == pytest.approx(exact, rel=1e-12)
        lam = largest_linear_lambda(rows)
        if expect is not None:
            assert lam == expect
        else:  # the first lambda where c (lam d)^2 <= 1 % of (1 - lam) |F|
            assert 0 < lam < 1
            assert c * (lam * d[0]) ** 2 <= 0.01 * (1 - lam) * f0[0] * (1 + 1e-12)
            assert c * (2 * lam * d[0]) ** 2 > 0.01 * (1 - 2 * lam) * f0[0]
