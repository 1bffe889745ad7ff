"""Hypothesis profiles of the property suite, chosen by the environment variable HYPOTHESIS_PROFILE.

- ``ci`` (default; ``make test``): derandomized, so every run checks the same examples
  and the suite repeats bit for bit; no database; each property runs its own example count
  (see :func:`examples`).
- ``thorough`` (``make test-thorough``): ten times the examples of ``ci``, random: a fresh
  sample each run from the seed ``make test-thorough`` prints (``--hypothesis-seed``), with no
  example database, so a run is never a replay of an earlier one and any failure can be
  replayed with ``make test-thorough SEED=<the printed seed>``.

Neither profile has a deadline: a slow machine makes a test slower, never failing.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, Phase, settings

#: examples per property in ``thorough`` relative to ``ci``
THOROUGH_FACTOR = 10

_COMMON = dict(
    deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large], print_blob=True
)
settings.register_profile("ci", derandomize=True, database=None, **_COMMON)
settings.register_profile("thorough", derandomize=False, database=None, **_COMMON)

PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
if PROFILE not in ("ci", "thorough"):
    raise RuntimeError(f"HYPOTHESIS_PROFILE: expected 'ci' or 'thorough'; found {PROFILE!r}")
settings.load_profile(PROFILE)


#: largest state dimension the properties draw (every n from 1 up to it occurs)
MAX_N = 12 if PROFILE == "thorough" else 8


def dims(small: int) -> int:
    """Largest ``n`` of a costlier property: ``small`` in ``ci``, 1.5 times that in ``thorough``."""
    return small if PROFILE == "ci" else (3 * small + 1) // 2


def examples(n_ci: int) -> int:
    """Example count of a property: ``n_ci`` under ``ci``, ``THOROUGH_FACTOR * n_ci`` under ``thorough``."""
    return n_ci * (THOROUGH_FACTOR if PROFILE == "thorough" else 1)


def budget(n_ci: int) -> settings:
    """``@settings`` of a property that runs :func:`examples` ``(n_ci)`` examples.

    The shrink phase is kept (a failure is reported in its simplest form) but the
    explain phase is dropped: it reruns the failing example many times, which costs
    minutes on the slow properties and adds nothing the printed blob does not give.
    """
    return settings(
        max_examples=examples(n_ci),
        phases=[Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink],
    )


#: leader iterations a property affords; the natural-gradient leader may need more (``test_leaders``)
MAX_ITER = 3000
