"""``pinadapt laws``: the registered estimation laws, their properties and options."""

from __future__ import annotations

import argparse
import json


def add_parser(commands) -> argparse.ArgumentParser:
    """The ``laws`` sub-command's parser."""
    parser = commands.add_parser("laws", help="list the estimation laws and their options")
    parser.add_argument("--json", action="store_true", help="a JSON list of objects")
    return parser


def main(args: argparse.Namespace) -> int:
    """Print every registered law: name, one line, properties, options with units."""
    from ..laws import describe_laws

    laws = describe_laws()
    if args.json:
        print(json.dumps(laws, indent=2))
        return 0
    for law in laws:
        properties = [p for p in ("bounded", "physically_consistent") if law[p]]
        print(
            f"{law['name']}: {law['summary']}"
            + (f" [{', '.join(properties)}]" if properties else "")
        )
        for option in law["options"]:
            print(
                f"    {option['name']} = {option['default']} [{option['unit']}]: {option['help']}"
            )
    return 0
