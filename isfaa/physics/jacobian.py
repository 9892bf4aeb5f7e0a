"""Block-sparse Jacobian of the SPH rates over a frozen pair list.

Unknowns per particle, in this order: velocity (d components), internal energy u,
density rho (nvar = d + 2).  Block row i holds one nvar x nvar block per column
particle j in {i} + neighbours(i), in increasing j, so the scalar matrix is CSR with
sorted columns (what PARDISO needs).  Terms add d(rate_i)/d(y_j) into ``blocks``;
the integrator turns D = d f/d y into its Newton matrix I - theta dt D.

Positions are not unknowns: r = r0 + dt [(1 - theta) v0 + theta v], so every term
receives ``dxdv`` = theta dt and adds the chain-rule part d f/d r * dxdv itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numba as nb
import numpy as np
import scipy.sparse as sp

from ..kernels.shapes import shape_df_over_q, shape_dg


@nb.njit(cache=True, inline="always")
def kernel_gradient_derivs(kind, dim, sigma, r, h):
    """G = (dW/dr)/r, dG/dr and dG/dh at (r, h):
    G = sigma/h^(d+2) g(q), dG/dr = sigma/h^(d+3) g'(q), dG/dh = -sigma/h^(d+3) [(d+2) g + q g']."""
    q = r / h
    g = shape_df_over_q(kind, dim, q)
    dg = shape_dg(kind, dim, q)
    c = sigma / h ** (dim + 3)
    return c * h * g, c * dg, -c * ((dim + 2) * g + q * dg)


@nb.njit(cache=True)
def _pattern(offsets, indices, nvar):
    n = offsets.size - 1
    slot_start = np.zeros(n + 1, np.int64)
    for i in range(n):
        slot_start[i + 1] = slot_start[i] + offsets[i + 1] - offsets[i] + 1
    diag_slot = np.empty(n, np.int64)
    pair_slot = np.empty(indices.size, np.int64)
    block_col = np.empty(slot_start[n], np.int64)
    for i in range(n):
        s = slot_start[i]
        placed = False
        for e in range(offsets[i], offsets[i + 1]):
            j = indices[e]
            if not placed and j > i:
                diag_slot[i] = s
                block_col[s] = i
                s += 1
                placed = True
            pair_slot[e] = s
            block_col[s] = j
            s += 1
        if not placed:
            diag_slot[i] = s
            block_col[s] = i
    return slot_start, diag_slot, pair_slot, block_col


@nb.njit(cache=True)
def _csr_pattern(slot_start, block_col, nvar):
    """indptr, cols of the scalar CSR matrix of the block pattern (sorted columns)."""
    n = slot_start.size - 1
    indptr = np.zeros(n * nvar + 1, np.int64)
    cols = np.empty(slot_start[n] * nvar * nvar, np.int32)
    k = 0
    for i in range(n):
        for a in range(nvar):
            for s in range(slot_start[i], slot_start[i + 1]):
                for b in range(nvar):
                    cols[k] = block_col[s] * nvar + b
                    k += 1
            indptr[i * nvar + a + 1] = k
    return indptr, cols


@nb.njit(cache=True, parallel=True)
def _fill(blocks, slot_start, diag_slot, nvar, factor, data):
    """data of I - factor * D in the CSR layout of ``_pattern``."""
    n = slot_start.size - 1
    for i in nb.prange(n):
        width = slot_start[i + 1] - slot_start[i]
        base = slot_start[i] * nvar * nvar
        for a in range(nvar):
            row = base + a * width * nvar
            for s in range(width):
                blk = slot_start[i] + s
                for b in range(nvar):
                    v = -factor * blocks[blk, a, b]
                    if blk == diag_slot[i] and a == b:
                        v += 1.0
                    data[row + s * nvar + b] = v


@nb.njit(cache=True, parallel=True)
def _fill_blocks(blocks, slot_start, diag_slot, factor, out):
    """out = the blocks of I - factor * D (same slots as ``blocks``)."""
    n, nvar = slot_start.size - 1, blocks.shape[1]
    for i in nb.prange(n):
        for s in range(slot_start[i], slot_start[i + 1]):
            for a in range(nvar):
                for b in range(nvar):
                    out[s, a, b] = -factor * blocks[s, a, b]
        for a in range(nvar):
            out[diag_slot[i], a, a] += 1.0


@dataclass
class BlockStore:
    """Storage a Jacobian hands on to the next (``from_pairs`` with ``recycle``): the values
    of D and one buffer for the blocks of I - factor D, with the count of that buffer's fills."""

    values: np.ndarray
    newton: np.ndarray
    newton_fills: int = 0


@dataclass
class BlockJacobian:
    """Pattern (from a row-sorted pair list) and values of d f / d y.  Slot s of block row i
    (s in slot_start[i]:slot_start[i + 1]) holds the block of column particle block_col[s]."""

    nvar: int
    slot_start: np.ndarray
    diag_slot: np.ndarray
    pair_slot: np.ndarray
    block_col: np.ndarray
    blocks: np.ndarray
    _store: BlockStore | None = field(default=None, repr=False)  # storage of the values and the Newton blocks
    version: int = 0  # counts the fills (``zero``): a NewtonMatrix made before the last one is stale
    _csr_pattern: tuple | None = field(default=None, repr=False)  # (indptr, cols), built on first use

    @property
    def nnz(self) -> int:
        """Scalar nonzeros of the pattern (slots x nvar^2)."""
        return int(self.slot_start[-1]) * self.nvar * self.nvar

    @property
    def indptr(self) -> np.ndarray:
        return self._csr()[0]

    @property
    def cols(self) -> np.ndarray:
        return self._csr()[1]

    def _csr(self) -> tuple:
        """The scalar CSR pattern, built only when a CSR matrix is asked for (PARDISO, SuperLU):
        the block preconditioners never read it, and at N = 1e4 (27M entries) it was most of
        the ~0.1 s a pattern took, on almost every step of the 1e4 white dwarf at K = 45."""
        if self._csr_pattern is None:
            self._csr_pattern = _csr_pattern(self.slot_start, self.block_col, self.nvar)
        return self._csr_pattern

    @classmethod
    def from_pairs(cls, offsets, indices, nvar: int, recycle: "BlockJacobian | None" = None) -> "BlockJacobian":
        """Pattern of the pair list, values zero.  ``recycle``: a Jacobian no longer in use whose
        block storage this one takes over where it is large enough (10 % headroom): a fresh
        150 MB array costs ~0.3 s of page faults on its first fill at N = 1e4, and the 1e4
        white dwarf at K = 45 rebuilds its list, and so the pattern, on almost every step."""
        slot_start, diag_slot, pair_slot, block_col = _pattern(offsets, indices, nvar)
        slots = slot_start[-1]
        store = recycle._store if recycle is not None and recycle.nvar == nvar else None
        if store is None or store.values.shape[0] < slots:
            capacity = int(1.1 * slots) + 1
            store = BlockStore(np.zeros((capacity, nvar, nvar)), np.empty((capacity, nvar, nvar)))
        if recycle is not None:
            recycle._store = None  # its blocks are this one's now: its Newton matrices turn stale
        blocks = store.values[:slots]
        blocks[:] = 0.0
        return cls(nvar, slot_start, diag_slot, pair_slot, block_col, blocks, store)

    @property
    def shape(self) -> tuple[int, int]:
        n = (self.slot_start.size - 1) * self.nvar
        return n, n

    def zero(self) -> None:
        """Clear the values for a new fill; Newton matrices made before it turn stale."""
        self.blocks[:] = 0.0
        self.version += 1

    def in_use(self) -> bool:
        """Whether this Jacobian still owns its storage (``from_pairs`` with ``recycle`` takes it)."""
        return self._store is not None

    def newton_matrix(self, factor: float) -> sp.csr_matrix:
        """CSR matrix I - factor * D (factor = theta dt)."""
        data = np.empty(self.nnz)
        _fill(self.blocks, self.slot_start, self.diag_slot, self.nvar, factor, data)
        return sp.csr_matrix((data, self.cols, self.indptr), shape=self.shape)

    def newton_blocks(self, factor: float) -> "BlockRows":
        """I - factor * D as block rows (no CSR: what the block preconditioners read), in one
        buffer of the Jacobian's storage, overwritten by the next call."""
        out = self._store.newton[:self.blocks.shape[0]]
        _fill_blocks(self.blocks, self.slot_start, self.diag_slot, factor, out)
        self._store.newton_fills += 1
        return BlockRows(self.slot_start, self.block_col, out, self.diag_slot)

    def newton_system(self, factor: float) -> "NewtonMatrix":
        """I - factor * D, converted to CSR or block rows only when a solver asks for one."""
        return NewtonMatrix(self, factor)

    def rate_matrix(self) -> sp.csr_matrix:
        """D itself (for tests): I - (-1) D minus I."""
        m = self.newton_matrix(-1.0)
        return m - sp.identity(m.shape[0], format="csr")


class BlockRows(NamedTuple):
    """A block-sparse matrix by block rows: row i's blocks are blocks[slot_start[i]:slot_start[i + 1]]
    (columns block_col, increasing), its diagonal block blocks[diag[i]]."""

    slot_start: np.ndarray
    block_col: np.ndarray
    blocks: np.ndarray
    diag: np.ndarray


class NewtonMatrix:
    """The Newton matrix I - factor * D of a :class:`BlockJacobian`, built in the layout a solver
    reads: ``csr()`` for PARDISO / SuperLU, ``block_rows()`` for the block preconditioners (at
    N = 1e4 the CSR fill and its conversion back to blocks took 0.4 s each per Jacobian).
    Each is built once.  The Jacobian's values must not change while it is in use, and the
    block rows of every Newton matrix of one Jacobian share one buffer: a preconditioner
    that reads them (block SGS) is factorised again from the newest.  Building a layout after
    the Jacobian was refilled (``zero``) or gave its storage away, or asking for block rows
    another matrix has since overwritten, raises ``RuntimeError`` (a CSR once built is a copy
    and stays valid)."""

    def __init__(self, jac: BlockJacobian, factor: float) -> None:
        self.jac, self.factor = jac, factor
        self._version = jac.version
        self._csr = self._rows = self._rows_store = None
        self._rows_fill = -1  # the shared buffer's fill count when this matrix's rows were written

    @property
    def shape(self) -> tuple[int, int]:
        return self.jac.shape

    def _check_current(self) -> None:
        if not self.jac.in_use():
            raise RuntimeError("stale Newton matrix: its Jacobian's storage was taken over by a newer Jacobian")
        if self.jac.version != self._version:
            raise RuntimeError("stale Newton matrix: its Jacobian was refilled after it was made "
                               "(ask the Jacobian for a new one: newton_system)")

    def csr(self) -> sp.csr_matrix:
        if self._csr is None:
            self._check_current()
            self._csr = self.jac.newton_matrix(self.factor)
        return self._csr

    def block_rows(self) -> BlockRows:
        if self._rows is None:
            self._check_current()
            self._rows = self.jac.newton_blocks(self.factor)
            self._rows_store = self.jac._store  # follows the buffer to a Jacobian that takes it over
            self._rows_fill = self._rows_store.newton_fills
        elif self._rows_fill != self._rows_store.newton_fills:
            raise RuntimeError("stale Newton matrix: another Newton matrix has overwritten the block rows "
                               "they share (of its Jacobian, or of one that took its storage over)")
        return self._rows


@nb.njit(cache=True, parallel=True)
def add_omega_chain_rule(coef, dom_drho, dom_dr, offsets, dxdv, blocks, diag_slot, pair_slot):
    """Blocks of the rates' dependence on their own particle's grad-h factor Omega_i:
    d rate_i,k / d y += coef[i, k] dOmega_i/dy for y = rho_i and, through r = r0 + dxdv v,
    the velocities of i and of its neighbours (``pairs.omega_derivatives``); coef[i, k] is
    d rate_i,k / d Omega_i (rows k of every unknown)."""
    n, nvar = coef.shape
    dim = dom_dr.shape[1]
    ir = dim + 1
    for i in nb.prange(n):
        di = diag_slot[i]
        own = np.zeros((nvar, dim))  # the velocity columns of i's own block, summed in registers
        for e in range(offsets[i], offsets[i + 1]):
            sj = pair_slot[e]
            for b in range(dim):
                d = dom_dr[e, b] * dxdv
                for k in range(nvar):
                    t = coef[i, k] * d
                    blocks[sj, k, b] += t
                    own[k, b] -= t
        for k in range(nvar):
            blocks[di, k, ir] += coef[i, k] * dom_drho[i]
            for b in range(dim):
                blocks[di, k, b] += own[k, b]
