"""Stellar equation of state: ideal ions, electron-positron gas of arbitrary degeneracy and
relativity (Helmholtz free-energy table, Timmes & Swesty 2000), blackbody radiation."""
from .composition import NUCLIDES, Composition, composition_from_spec
from .eos import StellarEOS, ThermoState
from .table import TableGrid, load_table

__all__ = ["NUCLIDES", "Composition", "composition_from_spec", "StellarEOS", "ThermoState",
           "TableGrid", "load_table"]
