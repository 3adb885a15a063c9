"""Test-wide settings: property tests draw the same examples on every run, so that the
suite (and CI) passes or fails the same way each time; edge cases found by hand or by a
random run are pinned with ``@example``."""

from hypothesis import settings

settings.register_profile("fpro", derandomize=True)
settings.load_profile("fpro")
