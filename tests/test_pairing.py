"""Nearest-neighbour pairing diagnostic (isfaa/stars/pairing.py)."""
from __future__ import annotations

import numpy as np

from isfaa.stars.pairing import PAIRED_Q, nearest_neighbour_q, pairing_summary


def cubic_lattice(side, spacing=1.0):
    g = np.arange(side) * spacing
    return np.stack([x.ravel() for x in np.meshgrid(g, g, g, indexing="ij")], 1)


def test_a_lattice_is_unpaired_at_its_spacing():
    pos = cubic_lattice(6)
    h = np.full(len(pos), 1.2)
    np.testing.assert_allclose(nearest_neighbour_q(pos, h), 1.0 / 1.2, rtol=1e-12)
    assert pairing_summary(pos, h) == {"nn_q_median": 1.0 / 1.2, "paired_fraction": 0.0}


def test_a_lattice_of_pairs_is_all_paired():
    base = cubic_lattice(5)
    pos = np.concatenate([base, base + [0.1, 0.0, 0.0]])  # every site holds a pair 0.1 apart
    h = np.full(len(pos), 1.2)
    out = pairing_summary(pos, h)
    np.testing.assert_allclose(out["nn_q_median"], 0.1 / 1.2, rtol=1e-9)
    assert out["paired_fraction"] == 1.0
    # half the pairs pulled apart to 0.45 (q = 0.375 > 1/3): half paired
    pulled = np.arange(0, len(base), 2)  # pairs pulled apart to 0.45 (q = 0.375 > 1/3): unpaired
    pos[len(base) + pulled, 0] += 0.35
    assert 0.1 / 1.2 < PAIRED_Q < 0.45 / 1.2
    assert pairing_summary(pos, h)["paired_fraction"] == 2 * (len(base) - len(pulled)) / len(pos)
