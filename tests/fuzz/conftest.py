"""Registers the hypothesis profiles (see `tests.fuzz.profiles`) before pytest loads the one asked for, and
loads `quick` when none was."""

from __future__ import annotations

from hypothesis import settings

from tests.fuzz.profiles import QUICK

if settings.get_current_profile_name() == "default":
    settings.load_profile(QUICK)
