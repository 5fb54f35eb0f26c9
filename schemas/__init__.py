"""The recording contract: JSON Schemas of every message (``*.json`` beside this file)
and the dataclasses they mirror (`climb.schemas.messages`)."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

__all__ = ["SCHEMA_DIR", "schema_bytes", "schema_json", "schema_path"]

SCHEMA_DIR = Path(__file__).resolve().parent


def schema_path(name: str) -> Path:
    """File of schema `name` ("climb.Stability" or "foxglove.FrameTransform")."""
    if name.startswith("foxglove."):
        return SCHEMA_DIR / "foxglove" / f"{name}.json"
    return SCHEMA_DIR / f"{name}.json"


@cache
def schema_bytes(name: str) -> bytes:
    return schema_path(name).read_bytes()


@cache
def schema_json(name: str) -> dict:
    return json.loads(schema_bytes(name))
