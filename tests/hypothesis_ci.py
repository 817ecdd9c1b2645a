"""The Hypothesis settings every property test of the readers runs with in CI."""

import os

from hypothesis import HealthCheck, settings

SCALE = float(os.environ.get("AETHER_HYPOTHESIS_SCALE", "1"))  # more examples locally: AETHER_HYPOTHESIS_SCALE=10


def ci(max_examples):
    """The settings of a property in CI: a fixed seed, a bounded number of examples, no example
    database (no run depends on another), and neither a deadline nor the too_slow health check
    (both time the machine, which is shared)."""
    return settings(max_examples=max(1, int(max_examples * SCALE)), derandomize=True, database=None, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
