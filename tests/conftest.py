"""Shared test settings: hypothesis profile with no deadline (numba kernels compile on first call)."""

from hypothesis import HealthCheck, settings

settings.register_profile("partflow", deadline=None, max_examples=40,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("partflow")
