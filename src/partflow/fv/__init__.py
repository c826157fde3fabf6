"""Finite-volume schemes."""

from partflow.fv.hyperbolic1d import FVResult, ScalarFVLaw, SystemFVLaw, solve_fv

__all__ = ["FVResult", "ScalarFVLaw", "SystemFVLaw", "solve_fv"]
from partflow.fv.cavity import FVCavityResult, solve_cavity_fv  # noqa: E402, F401  (issue 3: cavity FV reference)
