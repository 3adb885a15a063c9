"""Guide routes kept on disk: searched once per key, failures kept, bad entries not trusted."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from fpro.agents import envs
from fpro.agents.guide_cache import cached_guide_route, guide_key
from fpro.errors import FproError
from fpro.scene import load_scene

GUIDE = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 5.0, 0.0]])


@pytest.fixture
def searches(monkeypatch):
    """Replace the search by a counted stand-in returning GUIDE (or raising)."""
    calls: list[str] = []

    def search(scene, task_name):
        calls.append(task_name)
        if task_name == "S-2":
            raise FproError("no search route closes")
        return GUIDE.copy()

    monkeypatch.setattr(envs, "guide_route", search)
    return calls


def test_a_guide_is_searched_once_and_then_read(tmp_path, searches):
    scene = load_scene("simple")
    announced: list[int] = []
    guide, from_cache = cached_guide_route(scene, "S-1", tmp_path, lambda: announced.append(1))
    assert not from_cache and announced == [1] and searches == ["S-1"]
    again, from_cache = cached_guide_route(scene, "S-1", tmp_path, lambda: announced.append(1))
    assert from_cache and announced == [1] and searches == ["S-1"]
    np.testing.assert_array_equal(again, guide)


def test_a_failed_search_is_kept_as_its_message(tmp_path, searches):
    scene = load_scene("simple")
    for _ in range(2):
        with pytest.raises(FproError, match="no search route closes"):
            cached_guide_route(scene, "S-2", tmp_path)
    assert searches == ["S-2"]


def test_a_corrupt_entry_is_searched_again(tmp_path, searches):
    scene = load_scene("simple")
    cached_guide_route(scene, "S-1", tmp_path)
    (entry,) = tmp_path.glob("guide-*.npz")
    entry.write_bytes(entry.read_bytes()[:40])
    with pytest.warns(UserWarning, match="corrupt or stale"):
        guide, from_cache = cached_guide_route(scene, "S-1", tmp_path)
    assert not from_cache and searches == ["S-1", "S-1"]
    np.testing.assert_array_equal(guide, GUIDE)


def test_the_key_holds_the_task_and_the_numba_threads():
    scene = load_scene("simple")
    assert guide_key(scene, "S-1") != guide_key(scene, "S-2")
    before = numba.get_num_threads()
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread only")
    try:
        numba.set_num_threads(1)
        one = guide_key(scene, "S-1")
        numba.set_num_threads(2)
        assert guide_key(scene, "S-1") != one
    finally:
        numba.set_num_threads(before)
