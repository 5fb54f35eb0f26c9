"""Rewrite ``schemas/climb.*.json`` from the dataclasses: ``python -m climb.schemas.generate``."""

from __future__ import annotations

import json

from climb.schemas import schema_path
from climb.schemas.messages import MESSAGES, schema_for


def render(name: str) -> str:
    return json.dumps(schema_for(name), indent=2) + "\n"


def main() -> None:
    for name in MESSAGES:
        schema_path(name).write_text(render(name))
        print(schema_path(name))


if __name__ == "__main__":
    main()
