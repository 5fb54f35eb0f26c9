"""Shared fixtures: one short real recording per session (physics, ~1 s)."""

from __future__ import annotations

import pytest

from climb.config import TrialConfig


def _ode_available() -> bool:
    from climb.record.ode_binding import available

    return available()


#: ODE needs Debian's libode8 (.ci/install-ode.sh); without it its cases skip with that message.
ODE = pytest.param("ode", marks=pytest.mark.skipif(not _ode_available(),
                                                   reason="libode.so.8 missing: apt-get install -y libode8"))
ENGINES = ("pybullet", "mujoco", ODE)


@pytest.fixture(scope="session", params=ENGINES)
def short_fa_recording(request, tmp_path_factory):
    """A 1.5 s `fa` trial at the paper's y0 = -0.1425 (real physics, real MCAP), once per
    engine: every test using it checks every engine's recording the same way."""
    from climb.record.runner import run_trial

    cfg = TrialConfig().with_overrides({"control.strategy": "fa", "start.y0_m": -0.1425, "duration_s": 1.5,
                                        "physics.engine": request.param})
    return run_trial(cfg, tmp_path_factory.mktemp(f"short_fa_{request.param}")).path


def as_schema_v2(src, dst):
    """`src` as climb wrote it before schema version 3: the same file without
    /contacts/window (every other topic is byte-identical) and schema_version "2"."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    with open(src, "rb") as fi, open(dst, "wb") as fo:
        reader = make_reader(fi)
        w = Writer(fo, compression=CompressionType.ZSTD)
        w.start(profile=reader.get_header().profile, library="climb")
        schemas, channels = {}, {}
        for schema, ch, msg in reader.iter_messages(log_time_order=False):
            if ch.topic == "/contacts/window":
                continue
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if ch.id not in channels:
                channels[ch.id] = w.register_channel(ch.topic, ch.message_encoding, schemas[schema.id])
            w.add_message(channels[ch.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        for att in reader.iter_attachments():
            w.add_attachment(att.create_time, att.log_time, att.name, att.media_type, att.data)
        for md in reader.iter_metadata():
            data = dict(md.metadata)
            if "schema_version" in data:
                data["schema_version"] = "2"
            w.add_metadata(md.name, data)
        w.finish()
    return dst

