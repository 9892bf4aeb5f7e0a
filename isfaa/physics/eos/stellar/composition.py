"""Fully ionised composition from mass fractions X_i (nuclide A_i, Z_i).

  1/abar = sum X_i / A_i,   ye = sum X_i Z_i / A_i,   zbar = abar ye,
  mu_e = 1 / ye,            mu_ion = abar
(the definitions of pynucastro's ``Composition`` and of Timmes & Swesty 2000, with the
integer mass number A standing for the nuclear mass in units of m_u).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

#: nuclide name -> (A, Z)
NUCLIDES: Mapping[str, tuple[int, int]] = MappingProxyType({
    "H1": (1, 1), "He4": (4, 2), "C12": (12, 6), "N14": (14, 7), "O16": (16, 8),
    "Ne20": (20, 10), "Na23": (23, 11), "Mg24": (24, 12), "Si28": (28, 14), "Fe56": (56, 26), "Ni56": (56, 28),
})
_BY_LOWER = {k.lower(): k for k in NUCLIDES}
SUM_TOLERANCE = 1e-6


def _canonical(name: str) -> str:
    key = _BY_LOWER.get(name.strip().lower())
    if key is None:
        raise ValueError(f"unknown nuclide {name.strip()!r}; known nuclides: {', '.join(NUCLIDES)}")
    return key


@dataclass(frozen=True)
class Composition:
    """Mass fractions by nuclide name, e.g. ``Composition({"C12": 0.5, "O16": 0.5})``.

    Fractions must be > 0 and sum to 1 within 1e-6; names are case-insensitive and
    stored canonically (``"c12"`` -> ``"C12"``).
    """

    mass_fractions: Mapping[str, float]
    abar: float = field(init=False)
    zbar: float = field(init=False)
    ye: float = field(init=False)

    def __post_init__(self) -> None:
        if not self.mass_fractions:
            raise ValueError("composition needs at least one nuclide, e.g. {'C12': 0.5, 'O16': 0.5}")
        fracs: dict[str, float] = {}
        for name, x in self.mass_fractions.items():
            key = _canonical(name)
            x = float(x)
            if not (x > 0.0 and math.isfinite(x)):
                raise ValueError(f"mass fraction of {key} must be a finite number > 0, got {x}")
            if key in fracs:
                raise ValueError(f"nuclide {key} given twice")
            fracs[key] = x
        total = math.fsum(fracs.values())
        if abs(total - 1.0) > SUM_TOLERANCE:
            raise ValueError(f"mass fractions must sum to 1 within {SUM_TOLERANCE:g}, got {total!r} "
                             f"({', '.join(f'{k}:{v:g}' for k, v in fracs.items())})")
        inv_abar = math.fsum(x / NUCLIDES[k][0] for k, x in fracs.items())
        ye = math.fsum(x * NUCLIDES[k][1] / NUCLIDES[k][0] for k, x in fracs.items())
        object.__setattr__(self, "mass_fractions", MappingProxyType(fracs))
        object.__setattr__(self, "abar", 1.0 / inv_abar)
        object.__setattr__(self, "ye", ye)
        object.__setattr__(self, "zbar", ye / inv_abar)

    @property
    def mu_e(self) -> float:
        """Electron molecular weight 1 / ye."""
        return 1.0 / self.ye

    @property
    def mu_ion(self) -> float:
        """Ion molecular weight abar."""
        return self.abar

    def spec(self) -> str:
        """The ``composition_from_spec`` string of this composition."""
        return ",".join(f"{k}:{v!r}" for k, v in self.mass_fractions.items())

    def __hash__(self) -> int:
        return hash(tuple(sorted(self.mass_fractions.items())))

    def __eq__(self, other) -> bool:
        return isinstance(other, Composition) and dict(self.mass_fractions) == dict(other.mass_fractions)


def composition_from_spec(spec: str) -> Composition:
    """Parse ``"C12:0.5,O16:0.5"`` or ``"He4:1"`` (names case-insensitive) into a Composition."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"composition spec must be a non-empty string like 'C12:0.5,O16:0.5', got {spec!r}")
    fracs: dict[str, float] = {}
    for item in spec.split(","):
        name, sep, value = item.partition(":")
        if not sep or not name.strip() or not value.strip():
            raise ValueError(f"bad composition item {item.strip()!r} in {spec!r}: expected NAME:FRACTION, "
                             f"e.g. 'C12:0.5,O16:0.5'")
        try:
            x = float(value)
        except ValueError:
            raise ValueError(f"mass fraction {value.strip()!r} of {name.strip()} is not a number") from None
        key = _canonical(name)
        if key in fracs:
            raise ValueError(f"nuclide {key} given twice in {spec!r}")
        fracs[key] = x
    return Composition(fracs)
