"""A pattern file naming a calibrated file (``material: {calibrated: PATH}``): its material and
creases sections are taken, the pattern's own keys win, and a bad file is one line at material.calibrated."""

from __future__ import annotations

import pytest
import yaml

from origami_ros.pattern import PatternError, pattern_from_dict
from origami_ros.resources import patterns_dir

CALIBRATED = {
    "physics": {"fold_width_m": 0.0012},
    "refused": [],
    "material": {"preset": "petg_prototype", "young": 1.7e9, "loss_factor": 0.03},
    "creases": {"stiffness": 1.2, "damping": 2.0e-4, "elastic_limit_deg": 25.0},
}


def two_panel(material: dict, creases: dict | None = None) -> dict:
    data = yaml.safe_load((patterns_dir() / "two_panel_fold.yaml").read_text())
    data["material"] = material
    if creases is not None:
        data["creases"] = creases
    return data


def test_the_named_file_gives_material_and_creases_relative_to_the_pattern(tmp_path):
    (tmp_path / "fits").mkdir()
    (tmp_path / "fits" / "calibrated.yaml").write_text(yaml.safe_dump(CALIBRATED))
    pattern = pattern_from_dict(two_panel({"calibrated": "fits/calibrated.yaml"}), str(tmp_path / "p.yaml"))
    assert pattern.material.young == 1.7e9 and pattern.material.loss_factor == 0.03
    assert pattern.material.thickness == 0.002  # the preset the file names fills the rest
    assert pattern.creases.stiffness == 1.2 and pattern.creases.damping == 2.0e-4
    assert pattern.creases.elastic_limit == pytest.approx(0.4363323, rel=1e-6)


def test_the_patterns_own_keys_win(tmp_path):
    (tmp_path / "calibrated.yaml").write_text(yaml.safe_dump(CALIBRATED))
    data = two_panel({"calibrated": "calibrated.yaml", "young": 2.2e9}, {"stiffness": 0.5})
    pattern = pattern_from_dict(data, str(tmp_path / "p.yaml"))
    assert pattern.material.young == 2.2e9 and pattern.creases.stiffness == 0.5
    assert pattern.creases.damping == 2.0e-4


@pytest.mark.parametrize("content, expected", [
    (None, "cannot read"),
    ("physics: {a: 1}\n", "no `material` and `creases` sections"),
    ("[not, a, mapping\n", "cannot read"),
    (yaml.safe_dump({**CALIBRATED, "material": {"calibrated": "x.yaml"}}), "names another calibrated file"),
])
def test_a_bad_calibrated_file_is_one_line_at_material_calibrated(tmp_path, content, expected):
    if content is not None:
        (tmp_path / "calibrated.yaml").write_text(content)
    with pytest.raises(PatternError) as caught:
        pattern_from_dict(two_panel({"calibrated": "calibrated.yaml"}), str(tmp_path / "p.yaml"))
    message = str(caught.value)
    assert "material.calibrated" in message and expected in message
    assert len(message.strip().splitlines()) == 1


def test_a_calibrated_value_that_is_no_path_is_refused():
    with pytest.raises(PatternError, match="material.calibrated"):
        pattern_from_dict(two_panel({"calibrated": 3}))
