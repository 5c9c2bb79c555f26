"""Mechanics: flank and ridge energies, equilibrium shape selection, ridge relaxation."""
