"""Write ``network_data.py``, the carbon-burning network's reactions, from pynucastro.

    python -m isfaa.physics.burning.make_network          # rewrites network_data.py
    python -m isfaa.physics.burning.make_network --check  # exit 1 if it is stale

The network is pynucastro's ``network_helper`` over p, 4He, 12C, 16O, 20Ne, 23Na, 24Mg
(REACLIB; Cyburt et al. 2010, ApJS 189, 240): both 12C+12C channels, 12C+16O, the alpha
and proton captures that follow, triple alpha, and the reverse rates by detailed balance
(pynucastro's ``DerivedRate`` sets).  Only pynucastro's tables are read here; the run
never imports pynucastro.  Reverse rates drop the nuclear partition functions (within
1e-4 of 1 below 2e9 K for these nuclei, and the reverse rates themselves are below
1e-20 of the forward ones there).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

NUCLEI = ("p", "he4", "c12", "o16", "ne20", "na23", "mg24")
TARGET = Path(__file__).with_name("network_data.py")


def _rate_sets(rate):
    sets = getattr(rate, "derived_sets", None) or rate.sets
    return [list(map(float, s.a)) for s in sets]


def _screen_pairs(rate) -> list[tuple[int, int, int, int]]:
    """(z1, a1, z2, a2) of the ion pairs screening ``rate`` (pynucastro's convention: the
    first two reactants; triple alpha as 4He+4He then 4He+8Be)."""
    ions = rate.ion_screen
    if not ions:
        return []
    if len(ions) == 3:
        return [(2, 4, 2, 4), (2, 4, 4, 8)]
    return [(ions[0].Z, ions[0].A, ions[1].Z, ions[1].A)]


def network_source() -> str:
    """The text of ``network_data.py`` for the pynucastro installed."""
    import pynucastro as pyna

    net = pyna.network_helper(list(NUCLEI), use_tabular_rates=False)
    nuclei = list(net.unique_nuclei)
    names = [str(n).lower() for n in nuclei]
    if tuple(names) != NUCLEI:
        raise RuntimeError(f"pynucastro ordered the nuclei as {names}, expected {list(NUCLEI)}")
    index = {str(n).lower(): k for k, n in enumerate(nuclei)}
    rates = net.get_rates()
    pairs: list[tuple[int, int, int, int]] = []
    lines = [
        '"""The carbon-burning network\'s data, written by ``make_network.py`` from pynucastro',
        f"{pyna.__version__} (REACLIB).  Do not edit: regenerate (see ``make_network.py``).",
        '"""',
        "",
        f"SPECIES = {tuple(names)!r}",
        f"A = {tuple(int(n.A) for n in nuclei)!r}",
        f"Z = {tuple(int(n.Z) for n in nuclei)!r}",
        "# nuclear masses (MeV), pynucastro's Nucleus.mass",
        f"MASS_MEV = {tuple(float(n.mass) for n in nuclei)!r}",
        "",
        "# one entry per reaction: name, reactant and product species indices (repeats count),",
        "# pynucastro's prefactor (1/n! for n identical reactants), density exponent,",
        "# Q (MeV), REACLIB coefficient sets a0..a6, indices into SCREEN_PAIRS",
        "REACTIONS = (",
    ]
    for r in rates:
        screens = []
        for pair in _screen_pairs(r):
            if pair not in pairs:
                pairs.append(pair)
            screens.append(pairs.index(pair))
        reactants = tuple(index[str(n).lower()] for n in r.reactants)
        products = tuple(index[str(n).lower()] for n in r.products)
        lines.append(f"    ({r.fname!r}, {reactants!r}, {products!r}, {float(r.prefactor)!r}, "
                     f"{int(r.dens_exp)!r}, {float(r.Q)!r},")
        lines.append(f"     {tuple(tuple(s) for s in _rate_sets(r))!r},")
        lines.append(f"     {tuple(screens)!r}),")
    lines += [")", "", "# (z1, a1, z2, a2) of each screened ion pair",
              f"SCREEN_PAIRS = {tuple(pairs)!r}", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Write the burning network's data from pynucastro.")
    parser.add_argument("--check", action="store_true", help="exit 1 if network_data.py is stale")
    args = parser.parse_args(argv)
    text = network_source()
    if args.check:
        current = TARGET.read_text() if TARGET.exists() else ""
        if current != text:
            print(f"{TARGET} is stale: run python -m isfaa.physics.burning.make_network", file=sys.stderr)
            return 1
        return 0
    TARGET.write_text(text)
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
