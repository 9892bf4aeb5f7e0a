"""Stellar models: 1D hydrostatic structures, their particle realisations and relaxation."""
