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
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .direct import softened_pair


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


@nb.njit(cache=True)
def target_groups(start, end, nxt, group_size):
    """Pre-order indices of the largest nodes holding <= group_size particles: they
    partition the particles into Morton-contiguous groups that share one walk."""
    n_nodes = start.size
    groups = np.empty(n_nodes, np.int64)
    count = 0
    k = 0
    while k < n_nodes:
        if end[k] - start[k] <= group_size:
            groups[count] = k
            count += 1
            k = nxt[k]
        else:
            k += 1
    return groups[:count].copy()


@nb.njit(cache=True, parallel=True, fastmath=True)
def group_walk(pos, mass, eps, order, nodes, start, end, nxt, leaf, groups, g_const,
               force_tab, pot_tab, pot_slope, q_max):
    """(acc, phi) at every particle, one walk per target group (results in original order).

    The acceptance test of ``tree_walk`` is applied to the whole group: the distance from
    the group's bounding box to the node's centre of mass must exceed r_open, and the
    distance between the two boxes the softened range q_max (eps_max,g + eps_max,n)/2 -
    stricter than per target, so every target of the group sees an admissible node.  The
    accepted nodes and the particles of the opened leaves are gathered into contiguous
    interaction lists, then summed for each target of the group.
    """
    n = pos.shape[0]
    n_nodes = nodes.shape[0]
    acc = np.zeros((n, 3))
    phi = np.zeros(n)
    n_chunks = min(N_CHUNKS, groups.size)
    for chunk in nb.prange(n_chunks):  # run under parallel_chunksize(1): dynamic hand-out
        nl = np.empty((n_nodes, 10))  # interaction lists, reused over the chunk's groups
        pl = np.empty((n, 5))
        pidx = np.empty(n, np.int64)
        for g in range(chunk * groups.size // n_chunks, (chunk + 1) * groups.size // n_chunks):
            _walk_group(g, groups, pos, mass, eps, order, nodes, start, end, nxt, leaf, g_const,
                        force_tab, pot_tab, pot_slope, q_max, nl, pl, pidx, acc, phi)
    return acc, phi


@nb.njit(cache=True, fastmath=True)
def _walk_group(g, groups, pos, mass, eps, order, nodes, start, end, nxt, leaf, g_const,
                force_tab, pot_tab, pot_slope, q_max, nl, pl, pidx, acc, phi):
    """Interaction lists of group g, then the sums for each of its targets."""
    n_nodes = nodes.shape[0]
    grow = nodes[groups[g]]
    glox, gloy, gloz = grow[NODE_LO], grow[NODE_LO + 1], grow[NODE_LO + 2]
    ghix, ghiy, ghiz = grow[NODE_HI], grow[NODE_HI + 1], grow[NODE_HI + 2]
    geps = grow[NODE_EPS_MAX]
    n_list = 0
    p_list = 0
    k = 0
    while k < n_nodes:
        row = nodes[k]
        if row[NODE_MASS] == 0.0:
            k = nxt[k]
            continue
        cx, cy, cz = row[NODE_COM], row[NODE_COM + 1], row[NODE_COM + 2]
        dx = max(glox - cx, 0.0, cx - ghix)
        dy = max(gloy - cy, 0.0, cy - ghiy)
        dz = max(gloz - cz, 0.0, cz - ghiz)
        if dx * dx + dy * dy + dz * dz > row[NODE_ROPEN2]:
            bx = max(row[NODE_LO] - ghix, 0.0, glox - row[NODE_HI])
            by = max(row[NODE_LO + 1] - ghiy, 0.0, gloy - row[NODE_HI + 1])
            bz = max(row[NODE_LO + 2] - ghiz, 0.0, gloz - row[NODE_HI + 2])
            soft = 0.5 * q_max * (geps + row[NODE_EPS_MAX])
            if bx * bx + by * by + bz * bz > soft * soft:
                nl[n_list, 0], nl[n_list, 1], nl[n_list, 2] = cx, cy, cz
                nl[n_list, 3] = row[NODE_MASS]
                for c in range(6):
                    nl[n_list, 4 + c] = row[NODE_Q + c]
                n_list += 1
                k = nxt[k]
                continue
        if leaf[k]:
            for j in range(start[k], end[k]):
                pl[p_list, 0], pl[p_list, 1], pl[p_list, 2] = pos[j, 0], pos[j, 1], pos[j, 2]
                pl[p_list, 3] = mass[j]
                pl[p_list, 4] = eps[j]
                pidx[p_list] = j
                p_list += 1
            k = nxt[k]
        else:
            k += 1
    gk = groups[g]
    for t in range(start[gk], end[gk]):
        xi, yi, zi = pos[t, 0], pos[t, 1], pos[t, 2]
        ei = eps[t]
        ax = ay = az = 0.0
        pt = 0.0
        for m in range(n_list):
            dx = xi - nl[m, 0]
            dy = yi - nl[m, 1]
            dz = zi - nl[m, 2]
            rinv2 = 1.0 / (dx * dx + dy * dy + dz * dz)
            rinv = np.sqrt(rinv2)
            rinv3 = rinv * rinv2
            rinv5 = rinv3 * rinv2
            qx = nl[m, 4] * dx + nl[m, 7] * dy + nl[m, 8] * dz
            qy = nl[m, 7] * dx + nl[m, 5] * dy + nl[m, 9] * dz
            qz = nl[m, 8] * dx + nl[m, 9] * dy + nl[m, 6] * dz
            rqr = dx * qx + dy * qy + dz * qz
            mk = nl[m, 3]
            pt -= mk * rinv + 0.5 * rqr * rinv5
            c = -mk * rinv3 - 2.5 * rqr * rinv5 * rinv2
            ax += c * dx + qx * rinv5
            ay += c * dy + qy * rinv5
            az += c * dz + qz * rinv5
        for m in range(p_list):
            if pidx[m] == t:
                continue
            ux = xi - pl[m, 0]
            uy = yi - pl[m, 1]
            uz = zi - pl[m, 2]
            f, p = softened_pair(ux * ux + uy * uy + uz * uz, 0.5 * (ei + pl[m, 4]), 3,
                                 force_tab, pot_tab, pot_slope, q_max)
            mj = pl[m, 3]
            pt += mj * p
            ax -= mj * f * ux
            ay -= mj * f * uy
            az -= mj * f * uz
        i = order[t]
        acc[i, 0] = g_const * ax
        acc[i, 1] = g_const * ay
        acc[i, 2] = g_const * az
        phi[i] = g_const * pt
