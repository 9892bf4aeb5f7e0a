"""Equations of state: each returns an ``EOSState`` with the derivatives a Newton
Jacobian needs (dP/drho at fixed u, dP/du at fixed rho)."""
from .base import EOS, EOSState
from .ideal_gas import IdealGas
from .polytrope import Polytrope
from .stellar import Composition, StellarEOS, ThermoState, composition_from_spec

__all__ = ["EOS", "EOSState", "IdealGas", "Polytrope", "StellarEOS", "Composition",
           "ThermoState", "composition_from_spec"]
