"""Barnes-Hut tree walk (3D): monopole + quadrupole far field, exact softened near field.

For a target at x and an accepted node (mass M, centre of mass c, traceless quadrupole Q),
with r = x - c:

    phi = -G [ M / |r| + (1/2) r.Q.r / |r|^5 ]
    a   = -G M r / |r|^3 + G [ Q.r / |r|^5 - (5/2) (r.Q.r) r / |r|^7 ]

A node is accepted when |r| > r_open (see ``tree_build``) *and* none of its particles can
be inside the softened range of the target: the distance from x to the node's bounding box
exceeds q_max (eps_i + eps_max)/2, so every accepted pair is Newtonian (GADGET-2's rule of
opening nodes within the softening, Springel 2005, MNRAS 364, 1105, sect. 3.1).  Opened
leaves are summed pair by pair with the same softened pair law as direct summation
(``direct.softened_pair``, eps_ij = (eps_i + eps_j)/2); hence theta -> 0 reproduces the
direct sum up to the order of summation.

``tree_walk`` walks each target alone; ``group_walk`` (the default) shares one walk and
one interaction list between groups of Morton-consecutive targets.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .pair_law import softened_pair
from .tree_build import (NODE_COM, NODE_EPS_MAX, NODE_HI, NODE_LO, NODE_MASS, NODE_Q,
                         NODE_ROPEN2)

N_CHUNKS = 64  # contiguous blocks of target groups, handed out dynamically to the threads


@nb.njit(cache=True, parallel=True)
def tree_walk(pos, mass, eps, order, nodes, start, end, nxt, leaf, g_const,
              force_tab, pot_tab, pot_slope, q_max):
    """(acc, phi) at every particle (sorted inputs, results in the original order)."""
    n = pos.shape[0]
    n_nodes = nodes.shape[0]
    acc = np.zeros((n, 3))
    phi = np.zeros(n)
    for t in nb.prange(n):
        xi, yi, zi = pos[t, 0], pos[t, 1], pos[t, 2]
        ei = eps[t]
        ax = ay = az = 0.0
        pt = 0.0
        k = 0
        while k < n_nodes:
            row = nodes[k]
            mk = row[NODE_MASS]
            if mk == 0.0:
                k = nxt[k]
                continue
            dx = xi - row[NODE_COM]
            dy = yi - row[NODE_COM + 1]
            dz = zi - row[NODE_COM + 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 > row[NODE_ROPEN2]:
                bx = max(row[NODE_LO] - xi, 0.0, xi - row[NODE_HI])
                by = max(row[NODE_LO + 1] - yi, 0.0, yi - row[NODE_HI + 1])
                bz = max(row[NODE_LO + 2] - zi, 0.0, zi - row[NODE_HI + 2])
                soft = 0.5 * q_max * (ei + row[NODE_EPS_MAX])
                if bx * bx + by * by + bz * bz > soft * soft:
                    rinv2 = 1.0 / r2
                    rinv = np.sqrt(rinv2)
                    rinv3 = rinv * rinv2
                    rinv5 = rinv3 * rinv2
                    qx = row[NODE_Q] * dx + row[NODE_Q + 3] * dy + row[NODE_Q + 4] * dz
                    qy = row[NODE_Q + 3] * dx + row[NODE_Q + 1] * dy + row[NODE_Q + 5] * dz
                    qz = row[NODE_Q + 4] * dx + row[NODE_Q + 5] * dy + row[NODE_Q + 2] * dz
                    rqr = dx * qx + dy * qy + dz * qz
                    pt -= mk * rinv + 0.5 * rqr * rinv5
                    c = -mk * rinv3 - 2.5 * rqr * rinv5 * rinv2
                    ax += c * dx + qx * rinv5
                    ay += c * dy + qy * rinv5
                    az += c * dz + qz * rinv5
                    k = nxt[k]
                    continue
            if leaf[k]:
                for j in range(start[k], end[k]):
                    if j == t:
                        continue
                    ux = xi - pos[j, 0]
                    uy = yi - pos[j, 1]
                    uz = zi - pos[j, 2]
                    f, p = softened_pair(ux * ux + uy * uy + uz * uz, 0.5 * (ei + eps[j]), 3,
                                         force_tab, pot_tab, pot_slope, q_max)
                    mj = mass[j]
                    pt += mj * p
                    ax -= mj * f * ux
                    ay -= mj * f * uy
                    az -= mj * f * uz
                k = nxt[k]
            else:
                k += 1
        i = order[t]
        acc[i, 0] = g_const * ax
        acc[i, 1] = g_const * ay
        acc[i, 2] = g_const * az
        phi[i] = g_const * pt
    return acc, phi


def target_groups(n, group_size):
    """Boundaries of the target groups: runs of ``group_size`` consecutive particles in
    Morton order (spatially compact), which share one walk."""
    return np.append(np.arange(0, n, group_size, dtype=np.int64), np.int64(n))


@nb.njit(cache=True, parallel=True, fastmath=True, error_model="numpy")
def group_walk(pos, mass, eps, order, nodes, start, end, nxt, leaf, groups, g_const,
               force_tab, pot_tab, pot_slope, q_max):
    """(acc, phi) at every particle, one walk per target group (results in original order).

    The acceptance test of ``tree_walk`` is applied to the whole group: the distance from
    the group's bounding box to the node's centre of mass must exceed r_open, and the
    distance between the two boxes the softened range q_max (eps_max,g + eps_max,n)/2 -
    stricter than per target, so every target of the group sees an admissible node.  The
    walk gathers three contiguous (structure-of-arrays) interaction lists: accepted
    multipoles, particles of opened leaves that lie outside the softened range of the whole
    group (point masses), and the remaining near particles (softened pair law); then each
    target of the group sums them (vectorised loops; near particles beyond q_max eps_ij of
    the target are Newtonian, only the others go through the softened pair law).
    """
    n = pos.shape[0]
    n_nodes = nodes.shape[0]
    acc = np.zeros((n, 3))
    phi = np.zeros(n)
    n_groups = groups.size - 1
    n_chunks = min(N_CHUNKS, n_groups)
    for chunk in nb.prange(n_chunks):  # run under parallel_chunksize(1): dynamic hand-out
        ml = np.empty((10, n_nodes))  # interaction lists, reused over the chunk's groups
        pl = np.empty((4, n))
        nl = np.empty((5, n))
        nidx = np.empty(n, np.int64)
        flag = np.empty(n, np.bool_)
        for g in range(chunk * n_groups // n_chunks, (chunk + 1) * n_groups // n_chunks):
            _walk_group(groups[g], groups[g + 1], pos, mass, eps, order, nodes, start, end, nxt,
                        leaf, g_const, force_tab, pot_tab, pot_slope, q_max, ml, pl, nl, nidx,
                        flag, acc, phi)
    return acc, phi


@nb.njit(cache=True, inline="always")
def group_box(g0, g1, pos, eps):
    """(lo x, y, z, hi x, y, z, largest softening) of the targets g0..g1-1."""
    glox, gloy, gloz = pos[g0, 0], pos[g0, 1], pos[g0, 2]
    ghix, ghiy, ghiz = glox, gloy, gloz
    geps = 0.0
    for t in range(g0, g1):
        glox, gloy, gloz = min(glox, pos[t, 0]), min(gloy, pos[t, 1]), min(gloz, pos[t, 2])
        ghix, ghiy, ghiz = max(ghix, pos[t, 0]), max(ghiy, pos[t, 1]), max(ghiz, pos[t, 2])
        geps = max(geps, eps[t])
    return glox, gloy, gloz, ghix, ghiy, ghiz, geps


@nb.njit(cache=True, inline="always")
def node_test(row, box, q_max):
    """(far, accept) of a node for a target group's ``box``: far = no softened pair with the
    group (boxes more than q_max (eps_max,g + eps_max,n)/2 apart); accept = far and the
    group's box beyond the node's opening radius from its centre of mass."""
    glox, gloy, gloz, ghix, ghiy, ghiz, geps = box
    cx, cy, cz = row[NODE_COM], row[NODE_COM + 1], row[NODE_COM + 2]
    dx = max(glox - cx, 0.0, cx - ghix)
    dy = max(gloy - cy, 0.0, cy - ghiy)
    dz = max(gloz - cz, 0.0, cz - ghiz)
    bx = max(row[NODE_LO] - ghix, 0.0, glox - row[NODE_HI])
    by = max(row[NODE_LO + 1] - ghiy, 0.0, gloy - row[NODE_HI + 1])
    bz = max(row[NODE_LO + 2] - ghiz, 0.0, gloz - row[NODE_HI + 2])
    soft = 0.5 * q_max * (geps + row[NODE_EPS_MAX])
    far = bx * bx + by * by + bz * bz > soft * soft
    return far, far and dx * dx + dy * dy + dz * dz > row[NODE_ROPEN2]


@nb.njit(cache=True, inline="always")
def push_multipole(ml, n_m, row):
    """ml[:, n_m] = the accepted node ``row``'s centre of mass, mass and 6 quadrupole components."""
    ml[0, n_m], ml[1, n_m], ml[2, n_m] = row[NODE_COM], row[NODE_COM + 1], row[NODE_COM + 2]
    ml[3, n_m] = row[NODE_MASS]
    for c in range(6):
        ml[4 + c, n_m] = row[NODE_Q + c]


@nb.njit(cache=True, inline="always")
def push_near(nl, nidx, n_n, j, pos, mass, eps):
    """nl[:, n_n] = particle j's position, mass and softening; nidx[n_n] = j (sorted index)."""
    nl[0, n_n], nl[1, n_n], nl[2, n_n] = pos[j, 0], pos[j, 1], pos[j, 2]
    nl[3, n_n] = mass[j]
    nl[4, n_n] = eps[j]
    nidx[n_n] = j


@nb.njit(cache=True, fastmath=True, error_model="numpy")  # no division checks: vectorises
def _walk_group(g0, g1, pos, mass, eps, order, nodes, start, end, nxt, leaf, g_const,
                force_tab, pot_tab, pot_slope, q_max, ml, pl, nl, nidx, flag, acc, phi):
    """Interaction lists of the targets g0..g1-1, then the sums for each of them."""
    n_nodes = nodes.shape[0]
    box = group_box(g0, g1, pos, eps)
    n_m = 0
    n_p = 0
    n_n = 0
    k = 0
    while k < n_nodes:
        row = nodes[k]
        if row[NODE_MASS] == 0.0:
            k = nxt[k]
            continue
        far, accept = node_test(row, box, q_max)
        if accept:
            push_multipole(ml, n_m, row)
            n_m += 1
            k = nxt[k]
        elif leaf[k]:
            if far:
                for j in range(start[k], end[k]):
                    pl[0, n_p], pl[1, n_p], pl[2, n_p] = pos[j, 0], pos[j, 1], pos[j, 2]
                    pl[3, n_p] = mass[j]
                    n_p += 1
            else:
                for j in range(start[k], end[k]):
                    push_near(nl, nidx, n_n, j, pos, mass, eps)
                    n_n += 1
            k = nxt[k]
        else:
            k += 1
    sum_group(g0, g1, pos, eps, order, g_const, force_tab, pot_tab, pot_slope, q_max, ml, n_m, pl, n_p,
              nl, nidx, n_n, flag, acc, phi)


@nb.njit(cache=True, fastmath=True, error_model="numpy")  # no division checks: vectorises
def sum_group(g0, g1, pos, eps, order, g_const, force_tab, pot_tab, pot_slope, q_max, ml, n_m, pl, n_p,
              nl, nidx, n_n, flag, acc, phi):
    """(acc, phi) of the targets g0..g1-1 from their gathered interaction lists: ``n_m``
    multipoles ``ml`` (com, mass, quadrupole), ``n_p`` Newtonian point masses ``pl``, and
    ``n_n`` near particles ``nl`` (position, mass, eps; sorted index ``nidx``), Newtonian
    beyond q_max eps_ij of the target, softened within."""
    for t in range(g0, g1):
        xi, yi, zi = pos[t, 0], pos[t, 1], pos[t, 2]
        ei = eps[t]
        ax = ay = az = 0.0
        pt = 0.0
        for m in range(n_m):  # multipoles
            dx = xi - ml[0, m]
            dy = yi - ml[1, m]
            dz = zi - ml[2, m]
            rinv2 = 1.0 / (dx * dx + dy * dy + dz * dz)
            rinv = np.sqrt(rinv2)
            rinv3 = rinv * rinv2
            rinv5 = rinv3 * rinv2
            qx = ml[4, m] * dx + ml[7, m] * dy + ml[8, m] * dz
            qy = ml[7, m] * dx + ml[5, m] * dy + ml[9, m] * dz
            qz = ml[8, m] * dx + ml[9, m] * dy + ml[6, m] * dz
            rqr = dx * qx + dy * qy + dz * qz
            mk = ml[3, m]
            pt -= mk * rinv + 0.5 * rqr * rinv5
            c = -mk * rinv3 - 2.5 * rqr * rinv5 * rinv2
            ax += c * dx + qx * rinv5
            ay += c * dy + qy * rinv5
            az += c * dz + qz * rinv5
        for m in range(n_p):  # Newtonian point masses
            dx = xi - pl[0, m]
            dy = yi - pl[1, m]
            dz = zi - pl[2, m]
            rinv2 = 1.0 / (dx * dx + dy * dy + dz * dz)
            rinv = np.sqrt(rinv2)
            mr = pl[3, m] * rinv
            pt -= mr
            c = mr * rinv2
            ax -= c * dx
            ay -= c * dy
            az -= c * dz
        for m in range(n_n):  # near particles outside q_max eps_ij of t: Newtonian (vectorised)
            ux = xi - nl[0, m]
            uy = yi - nl[1, m]
            uz = zi - nl[2, m]
            r2 = ux * ux + uy * uy + uz * uz
            reach = 0.5 * q_max * (ei + nl[4, m])
            newton = r2 >= reach * reach
            flag[m] = not newton  # the rest (and t itself) go through softened_pair below
            rinv2 = 1.0 / (r2 if newton else 1.0)
            rinv = np.sqrt(rinv2)
            mr = (nl[3, m] if newton else 0.0) * rinv
            pt -= mr
            c = mr * rinv2
            ax -= c * ux
            ay -= c * uy
            az -= c * uz
        for m in range(n_n):  # softened pairs
            if not flag[m] or nidx[m] == t:
                continue
            ux = xi - nl[0, m]
            uy = yi - nl[1, m]
            uz = zi - nl[2, m]
            f, p = softened_pair(ux * ux + uy * uy + uz * uz, 0.5 * (ei + nl[4, m]), 3,
                                 force_tab, pot_tab, pot_slope, q_max)
            mj = nl[3, m]
            pt += mj * p
            ax -= mj * f * ux
            ay -= mj * f * uy
            az -= mj * f * uz
        i = order[t]
        acc[i, 0] = g_const * ax
        acc[i, 1] = g_const * ay
        acc[i, 2] = g_const * az
        phi[i] = g_const * pt
