"""Barnes-Hut tree gravity (3D): O(N log N) drop-in replacement for ``DirectGravity``.

Octree in Morton order with monopole + quadrupole moments (``tree_build``), Barnes'
modified geometric opening criterion d > s/theta + delta, nodes inside the softening range
opened and their leaves summed pair by pair with the direct solver's softened pair law
(``tree_walk``).  Targets are walked in groups of ``group_size`` Morton-consecutive
particles that share one traversal and one interaction list, with the criterion applied to
the group's bounding box (stricter than per target; the default angle 0.5 is calibrated
for it: rms force error 4e-4 uniform / 2e-4 Plummer sphere at N = 1e5, 7e-4 / 4e-4 at
N = 3000 with almost no softening; ``group_size=1`` walks each target alone and needs
theta ~ 0.3 for the same accuracy).

References: Barnes & Hut 1986, Nature 324, 446 (algorithm); Barnes 1990, J. Comput. Phys.
87, 161 (grouped walks); Barnes 1994 (offset-corrected criterion); Springel 2005, MNRAS
364, 1105 (GADGET-2: softened leaves, stack-free walk, opening of nodes within the
softening).

Implicit steps freeze the walk (``freeze``, ``tree_plan``): the residual must be a smooth
function of the positions for Newton to converge, and a fresh walk is not.

The softening convention (eps_ij = (eps_i + eps_j)/2, kernel-consistent force of
``softening.py``), ``add`` and the near-field Jacobian are those of ``DirectGravity``
(shared base ``SoftenedGravity``), so theta -> 0 reproduces direct summation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .direct import SoftenedGravity
from .softening import softening_table
from .tree_build import Octree, build_octree
from .tidal import frozen_tidal
from .tree_plan import TreePlan, frozen_moments, frozen_walk, record_plan
from .tree_walk import group_walk, target_groups, tree_walk

DEFAULT_OPENING_ANGLE = 0.5
DEFAULT_LEAF_SIZE = 8
DEFAULT_GROUP_SIZE = 16


@dataclass(frozen=True)
class TreeGravity(SoftenedGravity):
    """Softened Newtonian gravity of point masses by a Barnes-Hut octree (3D, open boundaries).

    ``opening_angle`` theta: a node of size s (longest side of its particles' bounding box)
    whose centre of mass is offset by delta from the box centre is used as a multipole when
    its distance d > s/theta + delta; theta = 0 opens every node (direct sum).
    ``leaf_size``: particles per leaf (summed pair by pair when the leaf is opened).
    ``group_size``: targets sharing one walk (1 = per-target walk).
    Open boundaries only: periodic ``periods`` raise (use DirectGravity's nearest image).
    """

    opening_angle: float = DEFAULT_OPENING_ANGLE
    leaf_size: int = DEFAULT_LEAF_SIZE
    group_size: int = DEFAULT_GROUP_SIZE
    name: str = "gravity"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.kernel.dim != 3:
            raise ValueError(f"TreeGravity is 3D only, the kernel is {self.kernel.dim}D; "
                             "use DirectGravity (make_gravity('direct', ...)) in 2D")
        if not (math.isfinite(self.opening_angle) and self.opening_angle >= 0.0):
            raise ValueError(f"opening_angle must be finite and >= 0, got {self.opening_angle}")
        for attr in ("leaf_size", "group_size"):
            value = getattr(self, attr)
            if int(value) != value or value < 1:
                raise ValueError(f"{attr} must be a positive integer, got {value}")

    def build(self, pos, mass, eps) -> Octree:
        """The octree of the particles (Morton order, moments, opening radii)."""
        pos = np.asarray(pos, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"TreeGravity needs (N, 3) positions, got shape {pos.shape}")
        if not np.all(np.isfinite(pos)):
            raise ValueError("TreeGravity: non-finite particle positions")
        eps = np.asarray(eps, dtype=np.float64)
        if not np.all(eps > 0.0):
            raise ValueError("TreeGravity: softening lengths must be positive")
        return build_octree(pos, np.asarray(mass, dtype=np.float64), eps, self.opening_angle,
                            self.leaf_size)

    def accelerations(self, pos, mass, eps, periods):
        """(acc, phi) of every particle, same conventions as ``DirectGravity.accelerations``."""
        if np.any(np.asarray(periods) != 0.0):
            raise ValueError("TreeGravity supports open boundaries only (periods must be 0); "
                             "use DirectGravity (nearest-image) for periodic axes")
        n = len(pos)
        if n == 0:
            return np.zeros((0, 3)), np.zeros(0)
        return self.walk(self.build(pos, mass, eps))

    def walk(self, tree: Octree):
        """(acc, phi) of the tree's particles, in their original order."""
        tab = softening_table(self.kernel)
        if self.group_size > 1:
            groups = target_groups(tree.pos.shape[0], int(self.group_size))
            with numba.parallel_chunksize(1):  # blocks of groups handed out one at a time
                return group_walk(tree.pos, tree.mass, tree.eps, tree.order, tree.nodes,
                                  tree.start, tree.end, tree.next, tree.leaf, groups, self.g_const,
                                  tab.force, tab.potential, tab.potential_slope, tab.q_max)
        return tree_walk(tree.pos, tree.mass, tree.eps, tree.order, tree.nodes, tree.start, tree.end,
                         tree.next, tree.leaf, self.g_const, tab.force, tab.potential,
                         tab.potential_slope, tab.q_max)

    # -- a walk frozen over an implicit step (tree_plan) ------------------------
    def freeze(self, pos, mass, eps) -> TreePlan:
        """Tree and interaction lists at the reference positions ``pos``."""
        tree = self.build(pos, mass, eps)
        tab = softening_table(self.kernel)
        groups = target_groups(tree.pos.shape[0], int(self.group_size))
        offsets, node, kind = record_plan(tree.pos, tree.eps, tree.nodes, tree.next, tree.leaf, groups, tab.q_max)
        return TreePlan(tree.order, tree.start, tree.end, groups, offsets, node, kind)

    def frozen_accelerations(self, plan: TreePlan, pos, mass, eps):
        """(acc, phi) at the current positions from the frozen plan: a smooth function of
        them, equal to ``accelerations`` at the plan's reference positions."""
        spos, smass, seps, nodes = frozen_moments(plan, np.asarray(pos), np.asarray(mass), np.asarray(eps),
                                                  self.opening_angle)
        tab = softening_table(self.kernel)
        with numba.parallel_chunksize(1):  # blocks of groups handed out one at a time
            return frozen_walk(spos, smass, seps, plan.order, nodes, plan.start, plan.end, plan.groups, plan.offsets,
                               plan.node, plan.kind, self.g_const, tab.force, tab.potential,
                               tab.potential_slope, tab.q_max)

    def tidal_tensors(self, ctx, eps) -> np.ndarray:
        """d a_i / d x_i from the step's frozen walk (a fresh one where there is none):
        monopoles of the accepted nodes, the softened pair law for opened leaves."""
        p = ctx.particles
        plan = getattr(ctx, "gravity_plan", None)
        if plan is None or plan.n != p.n:
            plan = self.freeze(p.pos, p.mass, eps)
        spos, smass, seps, nodes = frozen_moments(plan, np.asarray(p.pos), np.asarray(p.mass), np.asarray(eps),
                                                  self.opening_angle)
        tab = softening_table(self.kernel)
        with numba.parallel_chunksize(1):  # blocks of groups handed out one at a time
            return frozen_tidal(spos, smass, seps, plan.order, nodes, plan.start, plan.end, plan.groups,
                                plan.offsets, plan.node, plan.kind, self.g_const, tab.force, tab.q_max)
