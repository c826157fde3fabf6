"""Numba kernels of the characteristic particle method (hot loops only; no argument checks)."""
