"""Numba kernels of MPPM (particle-to-point interpolation, bilinear pressure gradient)."""
