"""Shared fixtures (the paper's basis, system and augmenting map) and Hypothesis profiles.

Two Hypothesis profiles:

* ``ci`` (the default: ``make test``, and CI): derandomized, so every
  clone and every run draws the same examples; no example database, so what
  an earlier run found cannot change what the next one checks; no deadline
  and no ``too_slow`` health check, so the outcome does not depend on the
  speed of the machine.
* ``fuzz`` (``HYPOTHESIS_PROFILE=fuzz``, ``make fuzz``): random seeds and
  ``HYPOTHESIS_FUZZ_FACTOR`` (default 20) times each test's own number of
  examples, for hunting bugs.  A failure prints the ``@reproduce_failure``
  blob; add the failing draw to the test as an ``@example``.
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("ENDOIK_CACHE_DIR", "off")

import pytest  # noqa: E402
from hypothesis import HealthCheck, is_hypothesis_test, settings  # noqa: E402

import endoik as ek  # noqa: E402
from endoik.paper.experiment import PAPER_EPS  # noqa: E402

settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "fuzz",
    derandomize=False,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)


def _profile() -> str:
    """``HYPOTHESIS_PROFILE`` if set, else ``ci`` (also under ``CI=true``)."""
    return os.environ.get("HYPOTHESIS_PROFILE") or "ci"


# Before the test modules are imported: their @settings inherit from it.
PROFILE = _profile()
settings.load_profile(PROFILE)


def pytest_collection_modifyitems(items):
    """Under ``fuzz``, multiply each property test's own ``max_examples``."""
    if PROFILE != "fuzz":
        return
    factor = int(os.environ.get("HYPOTHESIS_FUZZ_FACTOR", "20"))
    for item in items:
        test = getattr(item, "obj", None)
        test = getattr(test, "__func__", test)
        if test is None or not is_hypothesis_test(test):
            continue
        # Explicit @settings win over a profile, so scale the settings Hypothesis
        # reads when the test runs.
        own = test._hypothesis_internal_use_settings
        test._hypothesis_internal_use_settings = settings(
            own, max_examples=own.max_examples * factor
        )


@pytest.fixture(autouse=True)
def _no_compilation_cache_left_on():
    """The command line turns JAX's on-disk cache on in its process when
    ``ENDOIK_CACHE_DIR`` names a folder (some modules set it for their workers); a test
    that runs the command line in this process must not leave it on for every later
    compilation of the session (a long session that wrote each of its thousands of
    programs there crashed once in JAX's cache writer)."""
    yield
    jax = sys.modules.get("jax")
    if jax is not None and jax.config.jax_compilation_cache_dir is not None:
        from jax._src import compilation_cache

        jax.config.update("jax_compilation_cache_dir", None)
        compilation_cache.reset_cache()


def pytest_report_header(config):
    return f"hypothesis profile: {PROFILE}"


@pytest.fixture(scope="session")
def basis():
    return ek.FourierBasis((1, 2), T=1.0)


@pytest.fixture(scope="session")
def chained():
    return ek.chained_form()


@pytest.fixture(scope="session")
def paper_map(basis):
    return ek.CoefficientScaling.paper(basis, 4, PAPER_EPS)
