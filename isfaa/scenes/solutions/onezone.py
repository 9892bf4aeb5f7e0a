"""Isochoric one-zone thermonuclear runaway: the reference for the burning scenes.

At fixed density, integrate the molar abundances Y and the specific internal energy u,
    dY/dt = Ydot(rho, T, Y),   du/dt = eps_nuc - eps_nu,   T = T_EOS(rho, u; Y_e, abar of Y),
with scipy's BDF at tight tolerances until T reaches ``t_stop``.  Independent of the
particles' network code: the rates, the screening (``chugunov_2007`` or ``screen5``) and
the neutrino losses (``sneut5``, Itoh et al. 1996) are pynucastro's own, over the same
nuclei, reverse rates with their partition functions; only the EOS (for T of u, as the
SPH run) is isfaa's StellarEOS.  Needs pynucastro (the ``test`` extra); ``available()``
says whether it is installed.
"""
from __future__ import annotations

import functools
import importlib.util
from dataclasses import dataclass

import numpy as np

NUCLEI = ("p", "he4", "c12", "o16", "ne20", "na23", "mg24")


def available() -> bool:
    return importlib.util.find_spec("pynucastro") is not None


@dataclass(frozen=True)
class OneZoneResult:
    t_runaway: float        # s at which T reached t_stop (nan if it did not by t_max)
    times: np.ndarray       # s
    temperature: np.ndarray  # K
    xmass: np.ndarray       # (len(times), ns) mass fractions
    e_nuc: float            # erg/g released by t_runaway
    e_nu: float             # erg/g lost to neutrinos by t_runaway


@functools.lru_cache(maxsize=1)
def _network():
    import warnings

    import pynucastro as pyna
    with warnings.catch_warnings():  # the reverse rates' nuclei without partition-function tables (p, 4He, 12C)
        warnings.simplefilter("ignore", UserWarning)
        return pyna.network_helper(list(NUCLEI), use_tabular_rates=False)


def _screen(name: str):
    from pynucastro import screening
    return {"chugunov_2007": screening.chugunov_2007, "screen5": screening.screen5, "none": None}[name]


def onezone_runaway(rho: float, temperature: float, xmass: np.ndarray, eos, *, t_stop: float = 1e9,
                    t_max: float = 1e9, screening: str = "chugunov_2007", neutrinos: bool = True,
                    rtol: float = 1e-10) -> OneZoneResult:
    """The isochoric runaway from (rho, T, X) (module docstring); ``xmass`` in the order of
    ``NUCLEI``; ``eos`` a StellarEOS whose own composition is X (it gives u(rho, T) at the
    start) and whose Coulomb setting is the run's."""
    import pynucastro as pyna
    from pynucastro.neutrino_cooling import sneut5
    from pynucastro.rates.rate import ThermoState

    net = _network()
    nuclei = list(net.unique_nuclei)
    a = np.array([n.A for n in nuclei], float)
    z = np.array([n.Z for n in nuclei], float)
    mass_erg = np.array([n.mass for n in nuclei]) * pyna.constants.constants.MeV2erg * pyna.constants.constants.N_A
    screen = _screen(screening)
    y0 = np.asarray(xmass, float) / a

    def temperature_of(y, u, t_guess):
        ye, abar = float(y @ z), 1.0 / float(y.sum())
        return float(eos.state(np.array([rho]), np.array([u]), t_guess=np.array([t_guess]), ye=np.array([ye]),
                               abar=np.array([abar])).temperature[0]), ye * abar, abar

    last_t = [temperature]

    def rhs(_, state):
        y, u = np.maximum(state[:-1], 0.0), state[-1]
        temp, zbar, abar = temperature_of(y, u, last_t[0])
        last_t[0] = temp
        comp = pyna.Composition(nuclei)
        for nucleus, x in zip(nuclei, y * a):
            comp.set_nuc(nucleus, float(x))
        ydots = net.evaluate_ydots(ThermoState(rho=rho, T=temp, comp=comp), screen_func=screen)
        ydot = np.array([ydots[n] for n in nuclei])
        eps_nu = sneut5(rho, temp, abar=abar, zbar=zbar) if neutrinos else 0.0
        return np.concatenate([ydot, [-(mass_erg @ ydot) - eps_nu, eps_nu]])

    def runaway(_, state):
        return temperature_of(np.maximum(state[:-2], 0.0), state[-2], last_t[0])[0] - t_stop
    runaway.terminal, runaway.direction = True, 1

    from scipy.integrate import solve_ivp
    u0 = float(eos.energy(np.array([rho]), np.array([temperature]))[0])  # the EOS's composition is X's
    sol = solve_ivp(lambda t, s: rhs(t, s[:-1]), (0.0, t_max), np.concatenate([y0, [u0, 0.0]]), method="BDF",
                    rtol=rtol, atol=np.concatenate([np.full(len(y0), 1e-14), [1e-12 * u0, 1e-12 * u0]]),
                    events=runaway, dense_output=False)
    temps = np.array([temperature_of(np.maximum(s[:-2], 0.0), s[-2], temperature)[0] for s in sol.y.T])
    t_run = float(sol.t_events[0][0]) if len(sol.t_events[0]) else float("nan")
    end = sol.y_events[0][0] if len(sol.t_events[0]) else sol.y[:, -1]
    return OneZoneResult(t_run, sol.t, temps, (np.maximum(sol.y[:-2], 0.0).T * a),
                         float(end[-2] - u0 + end[-1]), float(end[-1]))

