"""Every example pattern survives dump and reload unchanged, and dumping is deterministic."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from origami_ros.pattern import dump_pattern, load_pattern, pattern_from_dict

PATTERNS = sorted((Path(__file__).resolve().parent.parent / "patterns").glob("*.yaml"))


def test_there_are_example_patterns() -> None:
    assert any(p.stem == "two_panel_fold" for p in PATTERNS)


@pytest.mark.parametrize("path", PATTERNS, ids=[p.stem for p in PATTERNS])
def test_load_dump_reload_is_equal(path: Path, tmp_path: Path) -> None:
    original = load_pattern(path)
    text = dump_pattern(original)
    again = tmp_path / path.name
    again.write_text(text)
    reloaded = load_pattern(again)
    assert reloaded == original
    # dumping is a fixed point: the reload dumps to the same text
    assert dump_pattern(reloaded) == text


def test_computed_numbers_round_trip_exactly() -> None:
    """Regression: numbers were rounded to 9 decimals on dump, so a computed pattern reloaded unequal;
    motor angles (degrees in the file, radians inside) must come back bit for bit too."""
    path = next(p for p in PATTERNS if p.stem == "two_panel_fold")
    data = yaml.safe_load(path.read_text())
    data["key_points"][1]["x"] = 0.1 + 1e-12 / 3
    data["key_points"][1]["y"] = 1e-11
    original = pattern_from_dict(data)
    assert pattern_from_dict(yaml.safe_load(dump_pattern(original))) == original
    assert "x: 0.1\n" in dump_pattern(load_pattern(path)) or "x: 0.1," in dump_pattern(load_pattern(path))
