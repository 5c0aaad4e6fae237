"""The suite refuses a plugin older than its sources (tests/conftest.py, newer_sources)."""

from __future__ import annotations

import os
import time

from conftest import newer_sources


def test_plugin_older_than_sources_is_named(tmp_path):
    plugin = tmp_path / "famplugin.so"
    plugin.write_bytes(b"")
    os.utime(plugin, (0, 0))                       # built in 1970: every source is newer
    stale = newer_sources(plugin)
    assert "CMakeLists.txt" in stale
    assert "src/USER-FAM/bond_fam.cpp" in stale


def test_plugin_newer_than_sources_passes(tmp_path):
    plugin = tmp_path / "famplugin.so"
    plugin.write_bytes(b"")
    later = time.time() + 3600
    os.utime(plugin, (later, later))
    assert newer_sources(plugin) == []
    assert newer_sources(tmp_path / "missing.so") == []
