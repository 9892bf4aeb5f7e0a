"""TEMPORARY shim (replaced by the stellar EOS branch): composition parsing only."""
from __future__ import annotations

from dataclasses import dataclass

NUCLIDES = {"h1": (1, 1), "he4": (4, 2), "c12": (12, 6), "n14": (14, 7), "o16": (16, 8),
            "ne20": (20, 10), "mg24": (24, 12), "si28": (28, 14), "fe56": (56, 26), "ni56": (56, 28)}


@dataclass(frozen=True)
class Composition:
    fractions: tuple

    @property
    def abar(self):
        return 1.0 / sum(x / NUCLIDES[k][0] for k, x in self.fractions)

    @property
    def ye(self):
        return sum(x * NUCLIDES[k][1] / NUCLIDES[k][0] for k, x in self.fractions)

    @property
    def zbar(self):
        return self.abar * self.ye

    @property
    def mu_e(self):
        return 1.0 / self.ye


def composition_from_spec(spec: str) -> Composition:
    out = []
    for item in spec.split(","):
        name, _, x = item.partition(":")
        name = name.strip().lower()
        if name not in NUCLIDES:
            raise ValueError(f"unknown nuclide '{name}'; known: {', '.join(NUCLIDES)}")
        out.append((name, float(x)))
    if abs(sum(x for _, x in out) - 1) > 1e-6:
        raise ValueError("mass fractions must sum to 1")
    return Composition(tuple(out))
