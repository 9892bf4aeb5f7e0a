"""Octree construction for the Barnes-Hut solver (3D): Morton order, flat node arrays.

Particles are sorted along the Morton (Z-order) curve of a 21-bit-per-axis grid over their
bounding cube, so every octree node owns a contiguous range ``[start, end)`` of the sorted
particles.  Nodes are stored in depth-first pre-order: the first child of an internal node
``k`` is ``k + 1`` and ``next[k] = k + (size of k's subtree)`` skips the subtree, which gives
a stack-free walk (as in GADGET-2, Springel 2005, MNRAS 364, 1105).  Octree levels that do
not split the range are collapsed, so every internal node has >= 2 children and there are
at most 2 N - 1 nodes.

Each node carries (``NODE_*`` columns of one float row, so a node is one or two cache lines):
mass M, centre of mass c, the traceless quadrupole Q_ab = sum m (3 x_a x_b - |x|^2 d_ab)
about c (x = x_j - c), the tight bounding box [lo, hi] of its particles, the largest
softening length in it, and the squared opening radius

    r_open = s / theta + delta,   s = max_a (hi_a - lo_a),   delta = |c - (lo + hi)/2|

(Barnes' modified geometric criterion, Barnes 1994, in: Computational Astrophysics, p. 33;
Barnes & Hut 1986, Nature 324, 446): a node is accepted for a target at distance d from
its centre of mass when d > r_open.
"""
from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

MAX_LEVEL = 21  # bits per axis of the Morton key (3 x 21 = 63 bits in an int64)

# columns of the float node table
NODE_MASS = 0
NODE_COM = 1        # 1, 2, 3
NODE_ROPEN2 = 4
NODE_LO = 5         # 5, 6, 7
NODE_HI = 8         # 8, 9, 10
NODE_EPS_MAX = 11
NODE_Q = 12         # xx, yy, zz, xy, xz, yz: 12..17
NODE_COLUMNS = 18


class Octree(NamedTuple):
    """A built tree: particles in Morton order and the pre-order node table."""

    order: np.ndarray    # sorted index -> original index
    pos: np.ndarray      # (N, 3) positions in Morton order
    mass: np.ndarray
    eps: np.ndarray
    nodes: np.ndarray    # (n_nodes, NODE_COLUMNS) float table
    start: np.ndarray    # first particle of each node (sorted indexing)
    end: np.ndarray      # one past the last
    next: np.ndarray     # pre-order index after the node's subtree
    leaf: np.ndarray     # True for leaves (particles summed pair by pair when opened)

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]


@nb.njit(cache=True, inline="always")
def _spread3(v):
    """Insert two zero bits between each of the low 21 bits of v."""
    v &= 0x1FFFFF
    v = (v | (v << 32)) & 0x1F00000000FFFF
    v = (v | (v << 16)) & 0x1F0000FF0000FF
    v = (v | (v << 8)) & 0x100F00F00F00F00F
    v = (v | (v << 4)) & 0x10C30C30C30C30C3
    v = (v | (v << 2)) & 0x1249249249249249
    return v


@nb.njit(cache=True, parallel=True)
def morton_keys(pos, lo, scale):
    """63-bit Morton keys of the cells of a 2^21-per-axis grid with origin lo, cells 1/scale."""
    n = pos.shape[0]
    keys = np.empty(n, np.int64)
    top = (1 << MAX_LEVEL) - 1
    for i in nb.prange(n):
        key = 0
        for a in range(3):
            c = int((pos[i, a] - lo[a]) * scale)
            c = min(max(c, 0), top)
            key |= _spread3(c) << (2 - a)
        keys[i] = key
    return keys


@nb.njit(cache=True)
def _upper_bound(keys, lo, hi, shift, digit):
    """First index in [lo, hi) whose key digit at ``shift`` exceeds ``digit`` (sorted keys
    sharing all higher digits)."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if ((keys[mid] >> shift) & 7) <= digit:
            lo = mid + 1
        else:
            hi = mid
    return lo


@nb.njit(cache=True)
def build_nodes(keys, leaf_size):
    """Pre-order octree over sorted Morton keys: (start, end, next, leaf) per node."""
    n = keys.size
    cap = max(2 * n - 1, 1)
    start = np.empty(cap, np.int64)
    end = np.empty(cap, np.int64)
    parent = np.empty(cap, np.int64)
    leaf = np.zeros(cap, np.bool_)
    depth = 8 * (MAX_LEVEL + 2)
    st_s = np.empty(depth, np.int64)
    st_e = np.empty(depth, np.int64)
    st_l = np.empty(depth, np.int64)
    st_p = np.empty(depth, np.int64)
    bounds = np.empty(9, np.int64)
    st_s[0], st_e[0], st_l[0], st_p[0] = 0, n, 0, -1
    top = 1
    count = 0
    while top > 0:
        top -= 1
        s, e, lev, par = st_s[top], st_e[top], st_l[top], st_p[top]
        k = count
        count += 1
        start[k], end[k], parent[k] = s, e, par
        if e - s <= leaf_size:
            leaf[k] = True
            continue
        # collapse levels on which all keys of the range share their digit
        while lev < MAX_LEVEL and (keys[s] >> (3 * (MAX_LEVEL - 1 - lev))) == \
                (keys[e - 1] >> (3 * (MAX_LEVEL - 1 - lev))):
            lev += 1
        if lev == MAX_LEVEL:  # identical keys (coincident to 2^-21 of the box): one leaf
            leaf[k] = True
            continue
        shift = 3 * (MAX_LEVEL - 1 - lev)
        nb_ = 0
        b = s
        bounds[0] = s
        for digit in range(8):
            b2 = _upper_bound(keys, b, e, shift, digit)
            if b2 > b:
                nb_ += 1
                bounds[nb_] = b2
            b = b2
        for c in range(nb_ - 1, -1, -1):  # reversed, so that the first child pops first
            st_s[top], st_e[top], st_l[top], st_p[top] = bounds[c], bounds[c + 1], lev + 1, k
            top += 1
    size = np.ones(count, np.int64)
    for k in range(count - 1, 0, -1):  # children follow their parent in pre-order
        size[parent[k]] += size[k]
    nxt = np.arange(count) + size
    return start[:count].copy(), end[:count].copy(), nxt, leaf[:count].copy()


@nb.njit(cache=True, parallel=True)
def node_moments(pos, mass, eps, start, end, theta):
    """Float node table: mass, centre of mass, r_open^2, bounding box, max softening,
    quadrupole about the centre of mass (summed from each node's particle range)."""
    count = start.size
    nodes = np.zeros((count, NODE_COLUMNS))
    for k in nb.prange(count):
        s, e = start[k], end[k]
        m = 0.0
        cx = cy = cz = 0.0
        lox, loy, loz = pos[s, 0], pos[s, 1], pos[s, 2]
        hix, hiy, hiz = lox, loy, loz
        emax = 0.0
        for j in range(s, e):
            x, y, z = pos[j, 0], pos[j, 1], pos[j, 2]
            m += mass[j]
            cx += mass[j] * x
            cy += mass[j] * y
            cz += mass[j] * z
            lox, loy, loz = min(lox, x), min(loy, y), min(loz, z)
            hix, hiy, hiz = max(hix, x), max(hiy, y), max(hiz, z)
            emax = max(emax, eps[j])
        gx, gy, gz = 0.5 * (lox + hix), 0.5 * (loy + hiy), 0.5 * (loz + hiz)
        if m > 0.0:
            cx, cy, cz = cx / m, cy / m, cz / m
        else:
            cx, cy, cz = gx, gy, gz
        qxx = qyy = qzz = qxy = qxz = qyz = 0.0
        for j in range(s, e):
            dx, dy, dz = pos[j, 0] - cx, pos[j, 1] - cy, pos[j, 2] - cz
            r2 = dx * dx + dy * dy + dz * dz
            mj = mass[j]
            qxx += mj * (3.0 * dx * dx - r2)
            qyy += mj * (3.0 * dy * dy - r2)
            qzz += mj * (3.0 * dz * dz - r2)
            qxy += mj * 3.0 * dx * dy
            qxz += mj * 3.0 * dx * dz
            qyz += mj * 3.0 * dy * dz
        side = max(hix - lox, hiy - loy, hiz - loz)
        delta = np.sqrt((cx - gx) ** 2 + (cy - gy) ** 2 + (cz - gz) ** 2)
        if side == 0.0:
            r_open = delta  # all particles at one point: the monopole is exact
        elif theta > 0.0:
            r_open = side / theta + delta
        else:
            r_open = np.inf
        row = nodes[k]
        row[NODE_MASS] = m
        row[NODE_COM], row[NODE_COM + 1], row[NODE_COM + 2] = cx, cy, cz
        row[NODE_ROPEN2] = r_open * r_open
        row[NODE_LO], row[NODE_LO + 1], row[NODE_LO + 2] = lox, loy, loz
        row[NODE_HI], row[NODE_HI + 1], row[NODE_HI + 2] = hix, hiy, hiz
        row[NODE_EPS_MAX] = emax
        row[NODE_Q], row[NODE_Q + 1], row[NODE_Q + 2] = qxx, qyy, qzz
        row[NODE_Q + 3], row[NODE_Q + 4], row[NODE_Q + 5] = qxy, qxz, qyz
    return nodes


def build_octree(pos, mass, eps, theta: float, leaf_size: int) -> Octree:
    """Sort the particles in Morton order and build the node table (3D, N >= 1)."""
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    lo = pos.min(axis=0)
    side = float((pos.max(axis=0) - lo).max())
    scale = (1 << MAX_LEVEL) / side if side > 0.0 else 1.0
    keys = morton_keys(pos, lo, scale)
    order = np.argsort(keys, kind="stable")
    keys = keys[order]
    spos = np.ascontiguousarray(pos[order])
    smass = np.ascontiguousarray(mass[order], dtype=np.float64)
    seps = np.ascontiguousarray(eps[order], dtype=np.float64)
    start, end, nxt, leaf = build_nodes(keys, int(leaf_size))
    nodes = node_moments(spos, smass, seps, start, end, float(theta))
    return Octree(order, spos, smass, seps, nodes, start, end, nxt, leaf)
