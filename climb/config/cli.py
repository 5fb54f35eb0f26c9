"""`climb config`: every config field with its default (or resolved value), unit and
description, read from the config dataclasses and their field docstrings."""

from __future__ import annotations

import argparse
import shutil

from climb.cliargs import HelpFormatter, add_config_option, add_set_option, examples, parse_set
from climb.config.catalog import field_infos, fields_table
from climb.config.fields import flatten_dotted


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "config", help="list the config fields (--set FIELD=VALUE) with defaults and units",
        formatter_class=HelpFormatter,
        description="List every config field that --set, --config files and experiment "
                    "files can change: its dotted name, default (the paper's), unit and the "
                    "first sentence of its documentation (climb/config/sections.py has the "
                    "rest). With --config / --set: the resolved values instead of the defaults.",
        epilog=examples(
            "climb config                       # every field",
            "climb config robot friction        # fields whose name contains 'robot' or 'friction'",
            "climb config start --config data/scenarios/slope-10.toml --set start.y0_m=-0.1"))
    p.add_argument("filter", nargs="*", metavar="WORD",
                   help="show only fields whose dotted name contains one of these words")
    add_config_option(p)
    add_set_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from climb.config.catalog import LIST_HINT, did_you_mean
    from climb.config.loading import load_config
    from climb.errors import ConfigError

    infos = field_infos()
    if args.filter:
        infos = [i for i in infos if any(w.lower() in i.path.lower() for w in args.filter)]
        if not infos:
            words = " ".join(args.filter)
            hint = did_you_mean(args.filter[0], [i.path for i in field_infos()]) or \
                did_you_mean(args.filter[0], sorted({i.path.partition('.')[0] for i in field_infos()}))
            raise ConfigError(f"no config field name contains {words!r}"
                              f"{'; ' + hint if hint else ''} ({LIST_HINT} without a WORD)")
    values = None
    if args.config is not None or args.set:
        ov = parse_set(args.set)
        cfg = load_config(args.config)
        if ov:
            cfg = cfg.with_overrides(ov, source="--set")
        values = flatten_dotted(cfg.to_dict())
    width = shutil.get_terminal_size((120, 24)).columns
    print(fields_table(infos, values, width=max(width, 80)))
    return 0


