"""Regenerate pynucastro_co50.npz: pynucastro.eos.StellarEOS (electrons degenerate, with
positrons) for 50/50 C12/O16 by mass on a 12 x 12 log grid, rho in [1, 1e10] g/cc,
T in [1e4, 1e10] K.  Run:  python tests/data/make_pynucastro_reference.py
(``--compare``: print isfaa's errors against the stored table instead)."""
import sys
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




def compare():
    """Print isfaa's StellarEOS errors against the stored reference (no pynucastro needed)."""
    from isfaa.physics.eos import StellarEOS, composition_from_spec

    ref = np.load(Path(__file__).with_name("pynucastro_co50.npz"))
    vals = dict(zip(ref["fields"], ref["values"].T))
    s = StellarEOS(composition_from_spec("C12:0.5,O16:0.5")).thermo(ref["rho"], ref["temp"])
    print(f"isfaa StellarEOS vs pynucastro {ref['version']} StellarEOS, {ref['rho'].size} states, "
          "rho in [1, 1e10] g/cc, T in [1e4, 1e10] K, 50/50 C12/O16")
    for ours, theirs in (("pressure", "p"), ("energy", "e"), ("dp_drho", "dp_drho"),
                         ("dp_dT", "dp_dT"), ("du_dT", "de_dT"), ("gamma1", "gamma1")):
        err = np.abs(getattr(s, ours) / vals[theirs] - 1.0)
        k = np.argmax(err)
        print(f"  {ours:9s} max rel err {err.max():.2e} (median {np.median(err):.1e}), worst at "
              f"rho = {ref['rho'][k]:.3g}, T = {ref['temp'][k]:.3g}")


if __name__ == "__main__":
    compare() if "--compare" in sys.argv[1:] else main()
