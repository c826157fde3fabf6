"""Numba kernels of the prescribed-velocity particle transport (velocity fields, Runge-Kutta paths)."""
