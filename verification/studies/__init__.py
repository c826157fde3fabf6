"""Verification studies; each module registers its studies with ``verification.framework.register``."""

import matplotlib

matplotlib.use("Agg")
