"""Finite-volume schemes."""

from partflow.fv.hyperbolic1d import FVResult, ScalarFVLaw, SystemFVLaw, solve_fv

__all__ = ["FVResult", "ScalarFVLaw", "SystemFVLaw", "solve_fv"]
