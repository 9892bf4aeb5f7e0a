"""The implicit step's energy unknown: the specific energy u, or its thermal part e = u - u_c(rho).

In degenerate matter u is almost all the electrons' zero-temperature energy u_c(rho) (the
centre of a cold 1.2 Msun white dwarf: thermal part ~1e-4 of u), and T follows from the
small rest.  A step integrating du/dt = (P / rho^2) drho/dt makes an error of order
(delta rho / rho)^2 u per step in the cold part; the damping schemes (theta > 1/2, BDF2) make
it with one sign on oscillations with omega dt ~ 1, and over ~100 steps it reaches the thermal
part (measured: the accreting 1000-particle star's T_c at K = 100, docs/measurements.md).
With the unknown e = u - u_c(rho, Y_e) the cold part is exact at every state and a scheme's
error falls on e alone:
    de/dt = du/dt - g drho/dt,   g = du_c/drho = P_c / rho^2,
so the step's unknowns are y' = (v, e, rho), its rates f'_e = f_u - g f_rho, and the rates'
Jacobian in them
    D' = L D M - (dg/drho) f_rho  (the (e, rho) entry of the diagonal blocks),
L: row e of block row i minus g_i times its row rho; M: column rho of block column j plus
g_j times its column u (u = e + u_c(rho) at fixed e).  The Newton tolerance on e is then
relative to e itself, not to u.  The EOS supplies u_c (``cold_energy``: the T = 0 electron
gas of Chandrasekhar with each particle's Y_e, plus the Coulomb energy's Madelung part where
the EOS has one).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numba as nb
import numpy as np

ENERGY_VARIABLES = ("total", "thermal")


@dataclass(frozen=True)
class TotalEnergy:
    """The unknown is u itself: every map is the identity."""

    def pack(self, y: np.ndarray) -> np.ndarray:
        return y

    def energy(self, y: np.ndarray) -> np.ndarray:
        """u from the unknowns (n, d + 2)."""
        return y[:, -2].copy()

    def rates(self, f: np.ndarray, rho: np.ndarray) -> np.ndarray:
        return f

    def transform_jacobian(self, jac, rho: np.ndarray, f_rho: np.ndarray) -> None:
        return None


@dataclass(frozen=True)
class ThermalEnergy:
    """The unknown is e = u - u_c(rho); ``cold(rho)`` -> (u_c, du_c/drho, d^2u_c/drho^2) for the
    particles in their order (module docstring)."""

    cold: Callable

    def pack(self, y: np.ndarray) -> np.ndarray:
        """(v, u, rho) -> (v, e, rho)."""
        out = y.copy()
        out[:, -2] -= self.cold(y[:, -1])[0]
        return out

    def energy(self, y: np.ndarray) -> np.ndarray:
        """u = e + u_c(rho) from the unknowns (v, e, rho)."""
        return y[:, -2] + self.cold(y[:, -1])[0]

    def rates(self, f: np.ndarray, rho: np.ndarray) -> np.ndarray:
        """(a, du/dt, drho/dt) -> (a, de/dt, drho/dt) at densities rho."""
        out = f.copy()
        out[:, -2] -= self.cold(rho)[1] * f[:, -1]
        return out

    def transform_jacobian(self, jac, rho: np.ndarray, f_rho: np.ndarray) -> None:
        """D -> D' in place (module docstring), at the state of densities rho and rates f_rho."""
        _, g, dg = self.cold(rho)
        _thermal_blocks(jac.blocks, jac.slot_start, jac.block_col, jac.diag_slot, g, dg * f_rho)


def energy_variable(kind: str, eos, ye: np.ndarray | None = None, abar: np.ndarray | None = None):
    """The unknown ``kind`` ("total" or "thermal") for particles of electron fractions ``ye``
    and mean mass numbers ``abar`` (None: the EOS's own composition)."""
    if kind == "total":
        return TotalEnergy()
    if kind != "thermal":
        raise ValueError(f"implicit energy variable must be one of {', '.join(ENERGY_VARIABLES)}, got '{kind}'")
    if not hasattr(eos, "cold_energy"):
        name = "none" if eos is None else getattr(eos, "name", type(eos).__name__)
        raise ValueError(f"parameter 'implicit_energy' = 'thermal' needs an EOS with a cold part (stellar, "
                         f"degenerate_ideal); this scene's EOS is '{name}': use implicit_energy=total")
    return ThermalEnergy(lambda rho: eos.cold_energy(rho, ye, abar))


@nb.njit(cache=True)
def _thermal_blocks(blocks, slot_start, block_col, diag_slot, g, dg_f_rho):
    """blocks[s] -> L_i blocks[s] M_j for every slot s of block row i, column j; then the
    diagonal blocks' (e, rho) entry minus dg/drho f_rho (the unknowns' last two: e, rho)."""
    nvar = blocks.shape[1]
    ie, ir = nvar - 2, nvar - 1
    for i in range(slot_start.size - 1):
        for s in range(slot_start[i], slot_start[i + 1]):
            b = blocks[s]
            for c in range(nvar):
                b[ie, c] -= g[i] * b[ir, c]
            gj = g[block_col[s]]
            for r in range(nvar):
                b[r, ir] += gj * b[r, ie]
        blocks[diag_slot[i], ie, ir] -= dg_f_rho[i]
