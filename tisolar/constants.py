"""Physical constants, defined once (SI)."""

__all__ = ["STEFAN_BOLTZMANN"]

STEFAN_BOLTZMANN = 5.67e-8
"""Stefan–Boltzmann constant σ_T [W/(m²·K⁴)], the paper's value (Sect. 3.2)."""
