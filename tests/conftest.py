"""Shared fixtures: the real recordings of ../shared/data (tests skip cleanly without them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

#: ../shared/data beside the checkout (never copied into the repository).
SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture
def shared_data() -> Path:
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real recordings not available ({SHARED_DATA} absent)")
    return SHARED_DATA


@pytest.fixture
def rng():
    return np.random.default_rng(20060801)
