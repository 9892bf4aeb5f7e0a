"""Thermonuclear burning and thermal neutrino losses: a reaction network per particle.

- ``network_data.py``: the reactions (generated from pynucastro by ``make_network.py``);
- ``screening.py``: plasma screening (Chugunov et al. 2007; screen5);
- ``rates.py``: reaction rates, dY/dt and its exact derivatives in Y, T and rho;
- ``neutrinos.py``: thermal neutrino losses (Itoh et al. 1996, as sneut5);
- ``burn.py``: the per-particle implicit burn of one step, and its energy derivatives;
- ``source.py``: ``NuclearBurning``, the term a scene switches on.
"""
