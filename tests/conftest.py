"""Fixtures shared by the test modules."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest


@pytest.fixture
def write_board(tmp_path: Path, monkeypatch) -> Callable[..., Path]:
    """write_board(text, name="small.yaml"): the storyboard written into tmp_path, which
    becomes the working folder (so default outputs land in tmp_path/renders)."""
    monkeypatch.chdir(tmp_path)

    def write(text: str, name: str = "small.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
