"""GMRES of Newton-Krylov (isfaa/integrators/implicit/krylov.py): on the left it stops where
SciPy's gmres stops, with the same iterate; on the right its residual estimate is the true
unpreconditioned residual; either way it spends one product with A per iteration (one
finite-difference residual in Newton-Krylov) and none to check the result."""
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from isfaa.integrators.implicit.krylov import gmres, gmres_right


def _system(n=80, seed=0):
    rng = np.random.default_rng(seed)
    a = np.diag(np.linspace(1.0, 30.0, n)) + rng.normal(size=(n, n)) / np.sqrt(n)  # nonsymmetric
    precond = np.diag(1.0 / np.diag(a))  # Jacobi: a fixed linear operator
    return a, precond, rng.normal(size=n)


class _Counted:
    def __init__(self, m):
        self.m, self.calls = m, 0

    def __call__(self, v):
        self.calls += 1
        return self.m @ v


@pytest.mark.parametrize("rtol", [1e-1, 1e-3, 1e-8])
def test_stops_on_the_true_residual_with_one_product_per_iteration(rtol):
    a, m, b = _system()
    matvec, precond = _Counted(a), _Counted(m)
    x, history = gmres_right(matvec, precond, b, rtol, 60)
    true = np.linalg.norm(b - a @ x) / np.linalg.norm(b)
    # the least-squares residual is the unpreconditioned one up to rounding of the Arnoldi basis
    assert true == pytest.approx(history[-1], rel=1e-6)
    assert true <= rtol and np.all(history[:-1] > rtol)  # the first iteration that meets rtol
    assert matvec.calls == history.size and precond.calls == history.size + 1


def test_history_is_the_residual_of_every_iterate():
    a, m, b = _system(seed=1)
    _, history = gmres_right(lambda v: a @ v, lambda v: m @ v, b, 1e-10, 12)
    for k in (1, 4, 12):
        x_k, h_k = gmres_right(lambda v: a @ v, lambda v: m @ v, b, 0.0, k)
        np.testing.assert_allclose(h_k, history[:k], rtol=1e-10)
        assert np.linalg.norm(b - a @ x_k) / np.linalg.norm(b) == pytest.approx(history[k - 1], rel=1e-6)
    assert np.all(np.diff(history) <= 0.0)  # GMRES residuals never grow


def test_exhausted_solve_returns_maxiter_iterations_and_its_best_iterate():
    a, _, b = _system()
    x, history = gmres_right(lambda v: a @ v, lambda v: v, b, 1e-12, 5)
    assert history.size == 5 and history[-1] > 1e-12
    assert np.linalg.norm(b - a @ x) / np.linalg.norm(b) == pytest.approx(history[-1], rel=1e-6)


def test_zero_rhs_and_breakdown():
    x, history = gmres_right(lambda v: v, lambda v: v, np.zeros(6), 1e-3, 10)
    assert np.all(x == 0.0) and history.size == 0
    b = np.arange(1.0, 7.0)  # A = 2 I: the first Krylov vector holds the solution (breakdown)
    x, history = gmres_right(lambda v: 2.0 * v, lambda v: v, b, 0.0, 10)
    assert history.size == 1
    np.testing.assert_allclose(x, b / 2.0, rtol=1e-14)


@pytest.mark.parametrize("rtol", [1e-1, 1e-3, 1e-8])
def test_left_preconditioned_matches_scipy_with_one_product_fewer(rtol):
    # the reference: SciPy's gmres (left preconditioning, no restart), which stops on the
    # preconditioned residual |M^-1 (b - A x)| <= rtol |M^-1 b| and then spends one more
    # product with A on b - A x
    a, m, b = _system(seed=2)
    count = []
    ref, _ = spla.gmres(spla.aslinearoperator(a), b, M=spla.aslinearoperator(m), rtol=rtol, restart=60, maxiter=1,
                        callback=count.append, callback_type="pr_norm")
    matvec, precond = _Counted(a), _Counted(m)
    x, history = gmres(matvec, precond, b, rtol, 60)
    assert history.size == len(count)
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))
    assert matvec.calls == history.size and precond.calls == history.size + 1
    pre_res = np.linalg.norm(m @ (b - a @ x)) / np.linalg.norm(m @ b)
    assert pre_res == pytest.approx(history[-1], rel=1e-6) and pre_res <= rtol
