"""Regenerate pynucastro_co50.npz: pynucastro.eos.StellarEOS (electrons degenerate, with
positrons) for 50/50 C12/O16 by mass on a 12 x 12 log grid, rho in [1, 1e10] g/cc,
T in [1e4, 1e10] K.  Run:  python tests/data/make_pynucastro_reference.py"""
from pathlib import Path

import numpy as np
import pynucastro as pyna
from pynucastro.eos import StellarEOS

FIELDS = ("p", "e", "dp_drho", "dp_dT", "de_dT", "gamma1")


def reference(rho, temp):
    comp = pyna.Composition([pyna.Nucleus("c12"), pyna.Nucleus("o16")])
    comp.set_equal()
    eos = StellarEOS()
    return np.array([[getattr(eos.pe_state(r, t, comp), k) for k in FIELDS] for r, t in zip(rho, temp)])


def main():
    rr, tt = np.meshgrid(np.geomspace(1.0, 1e10, 12), np.geomspace(1e4, 1e10, 12), indexing="ij")
    rho, temp = rr.ravel(), tt.ravel()
    np.savez(Path(__file__).with_name("pynucastro_co50.npz"), rho=rho, temp=temp,
             values=reference(rho, temp), fields=np.array(FIELDS), version=pyna.__version__)


if __name__ == "__main__":
    main()
