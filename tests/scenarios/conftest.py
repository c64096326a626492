from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "telemetry"


@pytest.fixture
def telemetry():
    """A function returning a third-party recording from ../shared, skipping when absent."""

    def find(*parts: str) -> Path:
        path = SHARED.joinpath(*parts)
        if not path.exists():
            pytest.skip(f"third-party telemetry not available ({path})")
        return path

    return find
