"""Verification studies; each module registers its studies with ``partflow.verification.framework.register``."""

import matplotlib

matplotlib.use("Agg")
