"""Aggregation multigrid preconditioner for the block Newton matrix (``block-amg``).

Levels: the particles, in Morton order, are grouped ``ratio`` at a time into aggregates
(consecutive in Morton order, so spatially compact), and those again, until at most
``coarse_nodes`` remain.  Prolongation P is piecewise constant per unknown (each of the
nvar unknowns of an aggregate is copied to its members), restriction is P^T, and the
coarse matrix is the Galerkin product A_c = P^T A P: the block (a, b) is the sum of the
fine blocks A_ij over i in a, j in b (unsmoothed aggregation; Vanek, Mandel & Brezina
1996, Computing 56, 179; Notay 2010, ETNA 37, 123).  Every level keeps the block-row
layout, so its smoother is the symmetric block Gauss-Seidel sweep of ``linear.py``; the
coarsest level is solved by a dense LU.  One application is a V-cycle:
    x = S b;  x += P V(P^T (b - A x));  x += S (b - A x),
S the SGS sweep (one forward and one backward pass), V the same cycle one level down.
(Half of that smoothing, a forward sweep before and a backward one after, was tried: on
the 2000-particle white dwarf at K = 1000 GMRES then needs 187 iterations per step
against 128, and block SGS alone 200.)

Why: GMRES preconditioned by a one-level sweep (block Jacobi, block SGS) needs a number
of iterations that grows with dt, because a step of K dt_Courant couples particles ~K
kernel radii apart (sound crossing); the coarse levels carry that long-range coupling.
"""
from __future__ import annotations

import numba as nb
import numpy as np
import scipy.linalg as sla

from ...timing import Timers
from .linear import DirectSolver, as_block_rows, invert_diagonal, symmetric_block_gauss_seidel

DEFAULT_RATIO = 8          # particles (then aggregates) per aggregate: an octree cell's 2^3
DEFAULT_COARSE_NODES = 300  # the coarsest level's nodes (x nvar unknowns), solved densely


@nb.njit(cache=True)
def _galerkin(slot_start, block_col, blocks, ratio):
    """Coarse blocks of P^T A P for aggregates of ``ratio`` consecutive nodes: returns
    (slot_start, block_col, blocks, diag) of the coarse level, columns sorted per row."""
    n = slot_start.size - 1
    nvar = blocks.shape[1]
    nc = (n + ratio - 1) // ratio
    marker = -np.ones(nc, np.int64)
    # pass 1: the coarse pattern's row widths
    widths = np.zeros(nc, np.int64)
    for a in range(nc):
        for i in range(a * ratio, min((a + 1) * ratio, n)):
            for s in range(slot_start[i], slot_start[i + 1]):
                b = block_col[s] // ratio
                if marker[b] != a:
                    marker[b] = a
                    widths[a] += 1
    c_start = np.zeros(nc + 1, np.int64)
    for a in range(nc):
        c_start[a + 1] = c_start[a] + widths[a]
    c_col = np.empty(c_start[nc], np.int64)
    c_blocks = np.zeros((c_start[nc], nvar, nvar))
    c_diag = np.empty(nc, np.int64)
    where = -np.ones(nc, np.int64)  # slot of coarse column b in the current row, or -1
    for a in range(nc):
        # this row's columns, sorted
        k = 0
        lo = c_start[a]
        for i in range(a * ratio, min((a + 1) * ratio, n)):
            for s in range(slot_start[i], slot_start[i + 1]):
                b = block_col[s] // ratio
                if where[b] < 0:
                    where[b] = 0
                    c_col[lo + k] = b
                    k += 1
        row = np.sort(c_col[lo:lo + k])
        for t in range(k):
            c_col[lo + t] = row[t]
            where[row[t]] = lo + t
            if row[t] == a:
                c_diag[a] = lo + t
        for i in range(a * ratio, min((a + 1) * ratio, n)):
            for s in range(slot_start[i], slot_start[i + 1]):
                dst = where[block_col[s] // ratio]
                for p in range(nvar):
                    for q in range(nvar):
                        c_blocks[dst, p, q] += blocks[s, p, q]
        for t in range(k):
            where[row[t]] = -1
    return c_start, c_col, c_blocks, c_diag


@nb.njit(cache=True)
def _residual(slot_start, block_col, blocks, b, x, out):
    """out = b - A x over the block rows."""
    n, nvar = slot_start.size - 1, blocks.shape[1]
    for i in range(n):
        for p in range(nvar):
            acc = b[i * nvar + p]
            for s in range(slot_start[i], slot_start[i + 1]):
                j = block_col[s] * nvar
                for q in range(nvar):
                    acc -= blocks[s, p, q] * x[j + q]
            out[i * nvar + p] = acc


@nb.njit(cache=True)
def _restrict(r, ratio, nvar, nc):
    """P^T r: each aggregate's sum of its members' residuals, per unknown."""
    n = r.size // nvar
    out = np.zeros(nc * nvar)
    for i in range(n):
        a = i // ratio
        for p in range(nvar):
            out[a * nvar + p] += r[i * nvar + p]
    return out


@nb.njit(cache=True)
def _prolong_add(x, e, ratio, nvar):
    """x += P e: every member gets its aggregate's correction."""
    n = x.size // nvar
    for i in range(n):
        a = i // ratio
        for p in range(nvar):
            x[i * nvar + p] += e[a * nvar + p]


def _nodes(level) -> int:
    """Block rows (particles or aggregates) of a level (slot_start, block_col, blocks, diag)."""
    return level[0].size - 1


def _dense(level, nvar: int) -> np.ndarray:
    slot_start, block_col, blocks, _ = level
    n = slot_start.size - 1
    out = np.zeros((n * nvar, n * nvar))
    for i in range(n):
        for s in range(slot_start[i], slot_start[i + 1]):
            j = block_col[s]
            out[i * nvar:(i + 1) * nvar, j * nvar:(j + 1) * nvar] = blocks[s]
    return out


class AggregationMultigrid(DirectSolver):
    """V-cycle of unsmoothed aggregation multigrid with block SGS smoothing (module
    docstring); a preconditioner for Newton-Krylov only."""

    name = "block-amg"

    def __init__(self, timers: Timers, nvar: int, ratio: int = DEFAULT_RATIO,
                 coarse_nodes: int = DEFAULT_COARSE_NODES) -> None:
        super().__init__(timers)
        if ratio < 2:
            raise ValueError(f"aggregation ratio must be >= 2, got {ratio}")
        self.nvar, self.ratio, self.coarse_nodes = nvar, ratio, coarse_nodes
        self.levels: list = []

    def _operand(self, a):
        return as_block_rows(a, self.nvar)

    def _analyse(self, rows) -> None:
        pass

    def _factorize(self, rows) -> None:
        fine = tuple(rows)
        self.levels = [(fine, invert_diagonal(fine[2], fine[3]))]
        while _nodes(fine) > self.coarse_nodes:
            coarse = _galerkin(fine[0], fine[1], fine[2], self.ratio)
            self.levels.append((coarse, invert_diagonal(coarse[2], coarse[3])))
            fine = coarse
        self._coarse_lu = sla.lu_factor(_dense(fine, self.nvar)) if len(self.levels) > 1 else None

    @property
    def level_sizes(self) -> list[int]:
        return [_nodes(level) for level, _ in self.levels]

    def _cycle(self, k: int, b: np.ndarray) -> np.ndarray:
        if k == len(self.levels) - 1 and self._coarse_lu is not None:
            return sla.lu_solve(self._coarse_lu, b)
        level, inv = self.levels[k]
        x = np.empty(b.size)
        symmetric_block_gauss_seidel(*level, inv, b, x)
        if k + 1 < len(self.levels):
            r = np.empty(b.size)
            _residual(*level[:3], b, x, r)
            nc = _nodes(self.levels[k + 1][0])
            _prolong_add(x, self._cycle(k + 1, _restrict(r, self.ratio, self.nvar, nc)), self.ratio, self.nvar)
            _residual(*level[:3], b, x, r)
            dx = np.empty(b.size)
            symmetric_block_gauss_seidel(*level, inv, r, dx)
            x += dx
        return x

    def _solve(self, b):
        return self._cycle(0, np.ascontiguousarray(b, dtype=float))
