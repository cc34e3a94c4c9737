"""Atomic writes: complete files with ordinary permissions, nothing left on failure."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from mavsim._atomic import atomic_path, write_text_atomic


def test_written_file_has_the_permissions_of_a_new_file(tmp_path: Path) -> None:
    umask = os.umask(0o022)
    try:
        out = write_text_atomic("x", tmp_path / "sub" / "a.csv")
    finally:
        os.umask(umask)
    mode = stat.S_IMODE(out.stat().st_mode)
    # tempfile's private 0o600 would hide results from the rest of a research group
    assert mode == 0o666 & ~0o022
    assert out.read_text() == "x"


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    out = tmp_path / "b.txt"
    out.write_text("old")

    def interrupted() -> None:
        with atomic_path(out) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        interrupted()
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.txt"]
