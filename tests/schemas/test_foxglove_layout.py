"""docs/foxglove-layout.json (issue 33 item 8): Foxglove's layout for a climb recording.
Every panel of its tree is configured, every plotted path is a numeric field of a
recorded topic, the log panel shows a foxglove.Log topic, and the 3D panel follows a frame
the sample's /tf writes."""

from __future__ import annotations

import json
from pathlib import Path

from climb.schemas import schema_json
from climb.schemas.messages import TOPICS
from climb.trialfile import read_trial

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = json.loads((ROOT / "docs/foxglove-layout.json").read_text())
SAMPLE = ROOT / "data/samples/fa_pybullet_y-0.1425_s1_c3cb9fd32d1f.mcap"


def _panels(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _panels(node["first"]) + _panels(node["second"])


def test_every_panel_in_the_tree_is_configured():
    panels = _panels(LAYOUT["layout"])
    assert sorted(panels) == sorted(LAYOUT["configById"])
    assert {p.split("!")[0] for p in panels} == {"3D", "Plot", "RosOut"}


def test_plots_name_numeric_fields_of_recorded_topics():
    paths = [p["value"] for pid, cfg in LAYOUT["configById"].items() if pid.startswith("Plot!")
             for p in cfg["paths"]]
    assert "/stability.s_rad" in paths and "/command.c_left_rad_s" in paths
    for path in paths:
        topic, field = path.rsplit(".", 1)
        prop = schema_json(TOPICS[topic])["properties"][field]
        kinds = {alt.get("type") for alt in prop.get("anyOf", [prop])}  # S may be null
        assert {"number", "integer"} & kinds, path


def test_the_log_panel_and_the_3d_panel_match_the_recording():
    log = LAYOUT["configById"]["RosOut!climb-events"]["topicToRender"]
    assert TOPICS[log] == "foxglove.Log"
    three_d = LAYOUT["configById"]["3D!climb-scene"]
    assert set(three_d["topics"]) == {"/scene", "/tf"}
    rec = read_trial(SAMPLE, topics={"/tf"})
    children = {json.loads(d)["child_frame_id"] for d in rec.topic("/tf").data[:4]}
    assert three_d["followTf"] in children
