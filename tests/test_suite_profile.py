"""How thorough a run is (``tests/suite_profile.py``): the default profile checks a
subset of what the thorough one checks."""

from __future__ import annotations

import pytest

from suite_profile import PROFILE_ENV, count, profile, variants


def test_default_and_thorough_profiles(monkeypatch):
    monkeypatch.delenv(PROFILE_ENV, raising=False)
    assert profile() == "default" and count(1, 6) == 1
    assert variants(["a", "b", "c", "d"], ["d", "b"]) == ["b", "d"]  # every's order
    monkeypatch.setenv(PROFILE_ENV, " thorough ")
    assert profile() == "thorough" and count(1, 6) == 6
    assert variants(["a", "b", "c", "d"], ["d", "b"]) == ["a", "b", "c", "d"]


def test_a_default_variant_must_be_one_of_every_and_the_profile_a_known_one(monkeypatch):
    with pytest.raises(ValueError, match=r"default variants \['x'\]: expected some of"):
        variants(["a", "b"], ["x"])
    with pytest.raises(ValueError, match="expected some of"):
        variants(["a", "b"], [])
    monkeypatch.setenv(PROFILE_ENV, "quick")
    with pytest.raises(ValueError, match="REACHPARK_TEST_PROFILE = 'quick': expected one of"):
        profile()
