"""Issue 34 item 6 (config side): every physical field is bounded to a documented range the
model supports, refused in one line naming the field, the value and the range
(16d7abf accepted ``robot.mass_kg = 1e30``, ``control.omega_rad_s = 1e9`` and
``ode.max_step_size_s = 1e-9``, the last blamed on settling); no shipped experiment or
scenario file is refused, and the trial ids of the defaults do not move."""

from __future__ import annotations

from pathlib import Path

import pytest

import climb.config.sections as sections
from climb.config import TrialConfig
from climb.errors import ConfigError

BOUNDS = getattr(sections, "BOUNDS", {})  # the table of the bounds (none before issue 34)

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("field, value, range_", [
    ("robot.mass_kg", 1e30, "[0.5, 200] kg"),
    ("control.omega_rad_s", 1e9, "[0.001, 50] rad/s"),
    ("ode.max_step_size_s", 1e-9, "[1e-05, 0.01] s"),
    ("robot.friction", 100.0, "[0.01, 3]"),
    ("duration_s", 1e7, "[0.001, 3600] s"),
])
def test_the_probes_values_are_refused_in_one_line(field, value, range_):
    with pytest.raises(ConfigError) as info:
        TrialConfig().with_overrides({field: value})
    msg = str(info.value)
    assert f"{field} = {value!r}: outside the range the model supports (must be in {range_})" in msg
    assert "\n" not in msg


def _in_range(field: str):
    lo, hi, _ = BOUNDS[field]
    default = TrialConfig().to_dict()
    node = default
    for part in field.split("."):
        node = node[part] if isinstance(node, dict) else None
    return lo, hi, node


SECTION_FIELDS = sorted(f for f in BOUNDS if not f.startswith("obstacles."))


@pytest.mark.parametrize("field", SECTION_FIELDS)
def test_each_bound_takes_its_ends_and_refuses_beyond(field):
    lo, hi, default = _in_range(field)
    assert lo <= default <= hi  # the defaults are inside
    kind = type(default)
    for end in (lo, hi):
        try:
            TrialConfig().with_overrides({field: kind(end)})
        except ConfigError as exc:  # an end another field's rule refuses (e.g. the rate)
            assert "outside the range the model supports" not in str(exc)
    beyond = hi * 2 + 1 if kind is int else hi * 1.5 + 1e-3
    with pytest.raises(ConfigError):  # by its bound, or first by a rule tying it to another field
        TrialConfig().with_overrides({field: kind(beyond)})


def test_obstacle_bounds():
    from climb.config.sections import ObstacleConfig

    with pytest.raises(ConfigError, match=r"obstacles.x_m = 9.0: outside the range the model "
                                          r"supports \(must be in \[-5, 5\] m\)"):
        ObstacleConfig(shape="sphere", radius_m=0.05, x_m=9.0)
    ObstacleConfig(shape="sphere", radius_m=0.05, x_m=0.25, yaw_deg=60.0)


def test_the_trial_id_of_the_defaults_does_not_move():
    assert TrialConfig().trial_id == "859e204747c1"


@pytest.mark.parametrize("path", sorted((REPO / "data" / "experiments").glob("*.toml")),
                         ids=lambda p: p.name)
def test_every_shipped_experiment_is_accepted(path: Path):
    from climb.config.loading import load_toml

    if "family" in load_toml(path):  # a tuning file
        from climb.tune.spec import load_tuning

        load_tuning(path)
        return
    if "space" in load_toml(path):  # a calibration's space file (docs/calibration.md)
        from climb.calibrate.space import load_space

        assert load_space(path).fields
        return
    from climb.sweep.experiment import load_experiment

    assert len(load_experiment(path)) > 0


@pytest.mark.parametrize("path", sorted((REPO / "data" / "scenarios").glob("*.toml")),
                         ids=lambda p: p.name)
def test_every_shipped_scenario_is_accepted(path: Path):
    from climb.config import load_config

    load_config(path)


def test_the_docs_list_every_bound():
    assert BOUNDS, "climb.config.sections.BOUNDS is missing"
    text = (REPO / "docs" / "recording-format.md").read_text()
    for field, (lo, hi, unit) in BOUNDS.items():
        row = next((ln for ln in text.splitlines() if ln.startswith(f"| `{field}` |")), None)
        assert row is not None, f"docs/recording-format.md lists no bound of {field}"
        assert f"{lo:g}" in row and f"{hi:g}" in row, row
