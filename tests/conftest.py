"""Shared test settings: seeded hypothesis profile, Agg backend."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

from hypothesis import HealthCheck, settings

settings.register_profile(
    "pfik",
    derandomize=True,
    deadline=None,
    max_examples=int(os.environ.get("PFIK_HYPOTHESIS_EXAMPLES", "100")),
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.load_profile("pfik")
