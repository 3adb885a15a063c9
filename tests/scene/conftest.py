"""Shared fixtures: every field built by a test is cached in a temporary folder."""

from __future__ import annotations

import pytest

from fpro.scene import load_field, load_scene


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("FPRO_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "fpro-cache"))


@pytest.fixture(scope="session")
def simple_scene():
    return load_scene("simple")


@pytest.fixture(scope="session")
def simple_field(simple_scene, tmp_path_factory):
    return load_field(simple_scene, cache_dir=tmp_path_factory.mktemp("simple-cache"))
