"""``msl-scenario``: validate scenario files and list the shipped ones.

    msl-scenario check FILE_OR_NAME...   # one summary line per valid file (stdout);
                                         # "FILE: field: message" per bad one (stderr), exit 2
    msl-scenario list                    # shipped scenario names and paths
    msl-scenario path NAME               # print the path of a shipped scenario
    msl-scenario generate FAMILY --seed N [-o FILE]
                                         # a procedurally generated scenario (YAML)
    msl-scenario families                # the generator's families and seed ranges

Every file is validated the same way the nodes do before they start
(:func:`msl_sim.scenario.load_scenario`). A name without a path (``walls_30x20``)
resolves to a shipped scenario. ``generate`` writes YAML to stdout (or FILE)
that ``check`` accepts (:mod:`msl_sim.scenario.generate`); an unknown family
exits 2 naming it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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


def generate(family: str, seed: int, out: str | None) -> int:
    """Write the scenario of ``family`` and ``seed`` as YAML; 0, or 2 for bad input."""
    from msl_sim.scenario.generate import FAMILIES, generate, to_yaml

    if family not in FAMILIES:
        print(f"msl-scenario: unknown family {family!r}; known: {', '.join(FAMILIES)}",
              file=sys.stderr)
        return EXIT_INVALID_INPUT
    if seed < 0:
        print(f"msl-scenario: --seed must be >= 0, got {seed}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    text = to_yaml(generate(family, seed), family, seed)
    if out is None:
        sys.stdout.write(text)
        return 0
    try:
        Path(out).write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"msl-scenario: cannot write {out}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    return 0


def families() -> int:
    """Print every family with its description, then the seed ranges."""
    from msl_sim.scenario import generate as G

    for name, fam in G.FAMILIES.items():
        print(f"{name}\t{fam.description}")
    for role, rng in (("benchmark", G.BENCHMARK_SEEDS), ("validation", G.VALIDATION_SEEDS),
                      ("training", G.TRAINING_SEEDS)):
        print(f"# {role} seeds: {rng.start}..{rng.stop - 1}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``msl-scenario``; returns the process exit code."""
    parser = argparse.ArgumentParser(prog="msl-scenario", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    p_check = sub.add_parser("check", help="validate scenario files (or shipped names)")
    p_check.add_argument("files", nargs="+", metavar="FILE")
    sub.add_parser("list", help="list the shipped scenarios")
    p_path = sub.add_parser("path", help="print the path of a shipped scenario")
    p_path.add_argument("name")
    p_gen = sub.add_parser("generate", help="write a procedurally generated scenario")
    p_gen.add_argument("family", help="scenario family (see `msl-scenario families`)")
    p_gen.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    p_gen.add_argument("-o", "--output", default=None, metavar="FILE",
                       help="write the YAML here instead of stdout")
    sub.add_parser("families", help="list the generator's families and seed ranges")
    args = parser.parse_args(argv)

    if args.cmd == "check":
        return check(args.files)
    if args.cmd == "generate":
        return generate(args.family, args.seed, args.output)
    if args.cmd == "families":
        return families()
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
