"""Barnes-Hut walk with the tree and its interaction lists frozen (implicit steps).

A fresh tree walk is a discontinuous function of the positions: particles change cells
and nodes cross their opening radius.  Measured on the relaxed 1e4-particle white dwarf
(K = 25 step, scaled residual): second differences of the velocity residual along a line
stay at ~1e-4 when the step along the line is quartered, i.e. jumps 1000x Newton's
tolerance (1e-7), while direct summation gives smooth 3e-7 falling as the step squared.
Newton cannot converge below such jumps.

So an implicit step freezes the walk at its start (``freeze``): the node membership
(Morton order and particle ranges of the tree built at the reference positions) and, per
target group, the list of accepted nodes (multipole + quadrupole) and opened leaves.  At
any later state (``frozen_walk``) the node moments are recomputed from the current
positions with the same membership, and the recorded interactions are summed: a smooth
function of the positions, equal to a fresh walk at the reference state.  Leaf particles
take the per-pair law of the fresh walk (Newtonian beyond q_max eps_ij, else softened),
continuous across q_max, so particles may move into each other's softening during the step.
"""
from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from .tree_build import NODE_MASS, node_moments
from .tree_walk import N_CHUNKS, group_box, node_test, push_multipole, push_near, sum_group

MULTIPOLE, LEAF = 0, 1


class TreePlan(NamedTuple):
    """A walk frozen at reference positions (sorted = Morton order of that tree)."""

    order: np.ndarray     # sorted index -> original index
    start: np.ndarray     # particle range [start, end) of each node (sorted indexing)
    end: np.ndarray
    groups: np.ndarray    # target-group boundaries (sorted indexing)
    offsets: np.ndarray   # interactions of group g: entries offsets[g]:offsets[g + 1]
    node: np.ndarray      # node of each interaction
    kind: np.ndarray      # MULTIPOLE or LEAF

    @property
    def n(self) -> int:
        return self.order.size


@nb.njit(cache=True)
def _group_decisions(g0, g1, pos, eps, nodes, nxt, leaf, q_max, out_node, out_kind, fill, base):
    """The walk of ``_walk_group`` for targets g0..g1-1: count its interactions, and with
    ``fill`` write them at out_*[base:]."""
    n_nodes = nodes.shape[0]
    box = group_box(g0, g1, pos, eps)
    count = 0
    k = 0
    while k < n_nodes:
        row = nodes[k]
        if row[NODE_MASS] == 0.0:
            k = nxt[k]
            continue
        _, accept = node_test(row, box, q_max)
        if accept:
            if fill:
                out_node[base + count] = k
                out_kind[base + count] = MULTIPOLE
            count += 1
            k = nxt[k]
        elif leaf[k]:
            if fill:
                out_node[base + count] = k
                out_kind[base + count] = LEAF
            count += 1
            k = nxt[k]
        else:
            k += 1
    return count


@nb.njit(cache=True, parallel=True)
def record_plan(pos, eps, nodes, nxt, leaf, groups, q_max):
    """(offsets, node, kind): the interaction lists of every target group."""
    n_groups = groups.size - 1
    counts = np.zeros(n_groups, np.int64)
    dummy_n = np.empty(0, np.int64)
    dummy_k = np.empty(0, np.int8)
    for g in nb.prange(n_groups):
        counts[g] = _group_decisions(groups[g], groups[g + 1], pos, eps, nodes, nxt, leaf, q_max,
                                     dummy_n, dummy_k, False, 0)
    offsets = np.zeros(n_groups + 1, np.int64)
    for g in range(n_groups):
        offsets[g + 1] = offsets[g] + counts[g]
    node = np.empty(offsets[-1], np.int64)
    kind = np.empty(offsets[-1], np.int8)
    for g in nb.prange(n_groups):
        _group_decisions(groups[g], groups[g + 1], pos, eps, nodes, nxt, leaf, q_max, node, kind, True, offsets[g])
    return offsets, node, kind


@nb.njit(cache=True)
def gather_group(g, pos, mass, eps, nodes, start, end, offsets, node, kind, ml, nl, nidx):
    """The recorded interactions of target group g as contiguous lists: (n_m, n_n) accepted
    multipoles in ``ml`` (com, mass, 6 quadrupole components) and particles of opened
    leaves in ``nl`` (position, mass, eps; sorted index ``nidx``)."""
    n_m = 0
    n_n = 0
    for e in range(offsets[g], offsets[g + 1]):
        k = node[e]
        if kind[e] == MULTIPOLE:
            push_multipole(ml, n_m, nodes[k])
            n_m += 1
        else:
            for j in range(start[k], end[k]):
                push_near(nl, nidx, n_n, j, pos, mass, eps)
                n_n += 1
    return n_m, n_n


@nb.njit(cache=True, parallel=True)
def frozen_walk(pos, mass, eps, order, nodes, start, end, groups, offsets, node, kind, g_const,
                force_tab, pot_tab, pot_slope, q_max):
    """(acc, phi) in the original order from the recorded interactions (sorted inputs,
    ``nodes`` = moments at the current positions): each group's lists are gathered from its
    plan and summed by the fresh walk's ``sum_group``."""
    n = pos.shape[0]
    acc = np.zeros((n, 3))
    phi = np.zeros(n)
    n_groups = groups.size - 1
    n_chunks = min(N_CHUNKS, n_groups)
    for chunk in nb.prange(n_chunks):
        ml = np.empty((10, nodes.shape[0]))
        pl = np.empty((4, 1))
        nl = np.empty((5, n))
        nidx = np.empty(n, np.int64)
        flag = np.empty(n, np.bool_)
        for g in range(chunk * n_groups // n_chunks, (chunk + 1) * n_groups // n_chunks):
            n_m, n_n = gather_group(g, pos, mass, eps, nodes, start, end, offsets, node, kind, ml, nl, nidx)
            sum_group(groups[g], groups[g + 1], pos, eps, order, g_const, force_tab, pot_tab, pot_slope, q_max,
                      ml, n_m, pl, 0, nl, nidx, n_n, flag, acc, phi)
    return acc, phi


def frozen_moments(plan: TreePlan, pos, mass, eps, theta: float):
    """Sorted positions, masses, softenings and the node table at the current state."""
    spos = np.ascontiguousarray(pos[plan.order], dtype=np.float64)
    smass = np.ascontiguousarray(mass[plan.order], dtype=np.float64)
    seps = np.ascontiguousarray(eps[plan.order], dtype=np.float64)
    return spos, smass, seps, node_moments(spos, smass, seps, plan.start, plan.end, float(theta))
