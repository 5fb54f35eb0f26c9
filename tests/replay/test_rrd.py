"""The saved .rrd read back headless (rerun.chunk.RrdReader), and `rerun rrd verify`."""

from __future__ import annotations

import math
import subprocess
from collections import defaultdict

import numpy as np
import polars as pl
import pytest
from rerun.chunk import RrdReader

from climb.trialfile import read_trial
from climb.replay import layout as L
from climb.replay.load import load_replay
from climb.replay.rerun_io import rerun_executable, write_rrd
from climb.testing import replay_trial as trialgen
from .conftest import N_FRAMES

PER_STEP = {L.ROBOT, L.SPHERE, L.CONTACT_POINTS, L.CONTACT_FORCES, L.SUPPORT_P1, L.SUPPORT_P2,
            L.SUPPORT_P3, L.SUPPORT_TRIANGLE, L.REGION_D1, L.REGION_P2, *L.SERIES}


@pytest.fixture(scope="module")
def chunks(rrd_path):
    """entity path -> (temporal frames, static frames), each a polars DataFrame."""
    temporal: dict[str, list[pl.DataFrame]] = defaultdict(list)
    static: dict[str, list[pl.DataFrame]] = defaultdict(list)
    timelines: set[tuple[str, ...]] = set()
    for chunk in RrdReader(rrd_path).stream().to_chunks():
        df = pl.from_arrow(chunk.to_record_batch())
        names = tuple(chunk.timeline_names)
        timelines.add(names)
        (static if not names else temporal)[chunk.entity_path].append(df)
    merge = lambda d: {k: pl.concat(v, how="diagonal") for k, v in d.items()}  # noqa: E731
    return merge(temporal), merge(static), timelines


def test_only_the_sim_time_timeline_no_wall_clock(chunks):
    _, _, timelines = chunks
    assert timelines <= {(), (L.TIMELINE,)}


def test_entity_paths(chunks):
    temporal, static, _ = chunks
    assert PER_STEP | {L.LOG} <= set(temporal)
    assert {L.WORLD, L.REGION_D2, "/world/scene/ground/box", "/world/robot/shapes/robot/box",
            "/world/robot/shapes/robot/cylinder", "/world/sphere/shapes/sphere/ellipsoid"} <= set(static)
    assert all(e in static for e in L.SERIES)  # series styling (names, colours)


def test_one_row_per_recorded_frame(chunks):
    temporal, _, _ = chunks
    for entity in PER_STEP:
        df = temporal[entity]
        assert df.height == N_FRAMES, entity
        assert df[L.TIMELINE].n_unique() == N_FRAMES, entity


def test_s_values_equal_the_mcaps(chunks, trial_path):
    temporal, _, _ = chunks
    msgs = read_trial(trial_path).topic("/stability")
    df = temporal[f"{L.PLOT_S}/s"].sort(L.TIMELINE)
    t_ns = df[L.TIMELINE].cast(pl.Int64).to_list()
    s = [v[0] for v in df["Scalars:scalars"].to_list()]
    assert t_ns == msgs.log_time_ns
    for got, m in zip(s, msgs.decoded()):
        if m["s_rad"] is None:
            assert math.isnan(got)
        else:
            assert got == m["s_rad"]


def test_contacts_keep_their_per_frame_counts(chunks, trial_path):
    temporal, _, _ = chunks
    df = temporal[L.CONTACT_POINTS].sort(L.TIMELINE)
    counts = [len(v) for v in df["Points3D:positions"].to_list()]
    assert counts == [len(m["contacts"]) for m in read_trial(trial_path).topic("/contacts").decoded()]
    arrows = temporal[L.CONTACT_FORCES].sort(L.TIMELINE)
    assert [len(v) for v in arrows["Arrows3D:vectors"].to_list()] == counts


def test_missing_p2_gives_empty_rows_not_missing_rows(chunks):
    temporal, _, _ = chunks
    df = temporal[L.SUPPORT_P2].sort(L.TIMELINE)
    counts = [len(v) for v in df["Points3D:positions"].to_list()]
    assert [i for i, c in enumerate(counts) if c == 0] == sorted(trialgen.NO_P2_FRAMES)


def test_log_rows_and_blueprint_stored(chunks, rrd_path):
    temporal, _, _ = chunks
    texts = [v[0] for v in temporal[L.LOG]["TextLog:text"].to_list()]
    assert any(t.startswith("command:") for t in texts)
    assert len(RrdReader(rrd_path).blueprints()) == 1


def test_rerun_rrd_verify_passes(rrd_path):
    out = subprocess.run([rerun_executable(), "rrd", "verify", str(rrd_path)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]


def test_truncated_trial_converts_and_verifies(truncated_path, tmp_path):
    data = load_replay(truncated_path, with_analysis=False)
    rrd = write_rrd(data, tmp_path / "partial.rrd")
    out = subprocess.run([rerun_executable(), "rrd", "verify", str(rrd)], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    s = [c for c in RrdReader(rrd).stream().to_chunks()
         if c.entity_path == f"{L.PLOT_S}/s" and c.timeline_names]
    assert sum(c.num_rows for c in s) == len(data.stability.t_ns) < N_FRAMES
    assert sorted(p.name for p in tmp_path.iterdir()) == ["partial.rrd"]  # no .part left


def test_nothing_is_left_when_writing_fails(trial_path, tmp_path):
    from climb.errors import ReplayError

    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ReplayError, match="cannot write"):
        write_rrd(load_replay(trial_path, with_analysis=False), blocker / "out.rrd")
    assert np.array_equal(sorted(p.name for p in tmp_path.iterdir()), ["file"])


def test_the_recording_stream_adds_no_wall_clock_timeline(trial_path, tmp_path):
    """Even a plain `log` call (not only send_columns) gets sim_time alone, no log_time."""
    import rerun as rr

    from climb.replay.rerun_io import new_recording

    rec = new_recording(load_replay(trial_path, with_analysis=False))
    rec.save(tmp_path / "t.rrd")
    rec.set_time(L.TIMELINE, duration=1.5)
    rec.log("/probe", rr.Scalars(1.0))
    rec.disconnect()
    probe = [c for c in RrdReader(tmp_path / "t.rrd").stream().to_chunks() if c.entity_path == "/probe"]
    assert [list(c.timeline_names) for c in probe] == [[L.TIMELINE]]
