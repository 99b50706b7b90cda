"""``msl-scenario``: validate scenario files and list the shipped ones.

    msl-scenario check FILE_OR_NAME...   # one summary line per valid file (stdout);
                                         # "FILE: field: message" per bad one (stderr), exit 2
    msl-scenario list                    # shipped scenario names and paths
    msl-scenario path NAME               # print the path of a shipped scenario

Every file is validated the same way the nodes do before they start
(:func:`msl_sim.scenario.load_scenario`). A name without a path (``walls_30x20``)
resolves to a shipped scenario.
"""

from __future__ import annotations

import argparse
import sys

from msl_sim.errors import EXIT_INVALID_INPUT, ScenarioError
from msl_sim.scenario import find_scenario, list_scenarios, load_scenario


def check(items: list[str]) -> int:
    """Validate each file or shipped name; return 0 if all are valid, else 2."""
    status = 0
    for item in items:
        try:
            path = find_scenario(item)
            scn = load_scenario(path)
        except ScenarioError as exc:
            print(f"{item}: {exc.field}: {exc.message}", file=sys.stderr)
            status = EXIT_INVALID_INPUT
            continue
        print(f"{item}: OK {scn.summary()}")
    return status


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``msl-scenario``; returns the process exit code."""
    parser = argparse.ArgumentParser(prog="msl-scenario", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    p_check = sub.add_parser("check", help="validate scenario files (or shipped names)")
    p_check.add_argument("files", nargs="+", metavar="FILE")
    sub.add_parser("list", help="list the shipped scenarios")
    p_path = sub.add_parser("path", help="print the path of a shipped scenario")
    p_path.add_argument("name")
    args = parser.parse_args(argv)

    if args.cmd == "check":
        return check(args.files)
    if args.cmd == "list":
        for name in list_scenarios():
            print(f"{name}\t{find_scenario(name)}")
        return 0
    try:
        print(find_scenario(args.name))
    except ScenarioError as exc:
        print(f"{args.name}: {exc.field}: {exc.message}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
