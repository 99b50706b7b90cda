"""``msl-node``: list nodes, show one, dump its parameters (``ros2 node``, ``ros2 param dump``).

::

    msl-node list [-a] [-c]
    msl-node info NODE
    msl-node params NODE [NAME ...] [--timeout S]

``params`` asks the node's parameter services (``rcl_interfaces``
``list_parameters`` / ``get_parameters``, which every rclpy and rclcpp node
offers) and prints a parameter file, ``{/node: {ros__parameters: {...}}}``,
that ``--params-file`` accepts back (dotted names nested, as ``ros2 param
dump`` does). Exit codes: 0 ok, 1 unknown node or no answer, 2 bad arguments.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from msl_runtime.tools.common import (
    EXIT_FAILURE,
    EXIT_OK,
    add_graph_arguments,
    cli_node,
    err,
    is_hidden,
    out,
    spin_for,
)

PROG = "msl-node"


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``msl-node``."""
    p = argparse.ArgumentParser(prog=PROG, description="Node introspection (ros2 node / param).",
                                epilog="Exit codes: 0 ok, 1 unknown node or no answer, "
                                       "2 bad arguments.")
    sub = p.add_subparsers(dest="verb", required=True)
    ls = sub.add_parser("list", help="the nodes of the graph")
    ls.add_argument("-a", "--all", action="store_true", help="also hidden nodes")
    ls.add_argument("-c", "--count-nodes", action="store_true", help="only their number")
    add_graph_arguments(ls)
    info = sub.add_parser("info", help="publishers, subscriptions and services of a node")
    info.add_argument("node", help="node name, e.g. /localization")
    add_graph_arguments(info)
    pa = sub.add_parser("params", help="the node's parameters as a parameter file (YAML)")
    pa.add_argument("node", help="node name, e.g. /localization or /agent_0/search_agent")
    pa.add_argument("names", nargs="*", help="only these parameters (default: all)")
    pa.add_argument("--timeout", type=float, default=5.0, metavar="S",
                    help="wait at most S seconds for the node's parameter services (default 5)")
    add_graph_arguments(pa)
    return p


def full_name(name: str, ns: str) -> str:
    """``/ns/name`` of a node (namespace ``/`` gives ``/name``)."""
    return f"{ns.rstrip('/')}/{name}"


def _nodes(node: Any, include_hidden: bool) -> list[str]:
    names = sorted({full_name(n, ns) for n, ns in node.get_node_names_and_namespaces()})
    return [n for n in names if include_hidden or not is_hidden(n)]


def cmd_list(args: argparse.Namespace) -> int:
    """``msl-node list``."""
    with cli_node("node", args.use_sim_time) as (node, ex, stop):
        spin_for(ex, args.spin_time, stop)
        names = _nodes(node, args.all)
        if args.count_nodes:
            out(str(len(names)))
        else:
            for n in names:
                out(n)
    return EXIT_OK


def _split(full: str) -> tuple[str, str]:
    full = full if full.startswith("/") else "/" + full
    ns, _, name = full.rpartition("/")
    return name, ns or "/"


def cmd_info(args: argparse.Namespace) -> int:
    """``msl-node info``."""
    name, ns = _split(args.node)
    with cli_node("node", args.use_sim_time) as (node, ex, stop):
        spin_for(ex, args.spin_time, stop)
        if full_name(name, ns) not in _nodes(node, True):
            err(PROG, f"unknown node '{full_name(name, ns)}'")
            return EXIT_FAILURE
        out(full_name(name, ns))
        sections = (
            ("Subscribers", node.get_subscriber_names_and_types_by_node(name, ns)),
            ("Publishers", node.get_publisher_names_and_types_by_node(name, ns)),
            ("Service Servers", node.get_service_names_and_types_by_node(name, ns)),
            ("Service Clients", node.get_client_names_and_types_by_node(name, ns)),
        )
        for label, items in sections:
            out(f"  {label}:")
            for topic, types in sorted(items):
                out(f"    {topic}: {', '.join(types)}")
    return EXIT_OK


def parameter_value(v: Any) -> Any:
    """An ``rcl_interfaces/ParameterValue`` as a Python value (lists for arrays)."""
    from rcl_interfaces.msg import ParameterType as T

    fields = {T.PARAMETER_BOOL: "bool_value", T.PARAMETER_INTEGER: "integer_value",
              T.PARAMETER_DOUBLE: "double_value", T.PARAMETER_STRING: "string_value",
              T.PARAMETER_BYTE_ARRAY: "byte_array_value",
              T.PARAMETER_BOOL_ARRAY: "bool_array_value",
              T.PARAMETER_INTEGER_ARRAY: "integer_array_value",
              T.PARAMETER_DOUBLE_ARRAY: "double_array_value",
              T.PARAMETER_STRING_ARRAY: "string_array_value"}
    if v.type not in fields:
        return None
    value = getattr(v, fields[v.type])
    if v.type == T.PARAMETER_BYTE_ARRAY:
        return [int.from_bytes(b, "little") if isinstance(b, bytes) else int(b) for b in value]
    return list(value) if v.type >= T.PARAMETER_BYTE_ARRAY else value


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """``{"a.b": 1, "c": 2}`` -> ``{"a": {"b": 1}, "c": 2}`` (sorted, as ros2 param dump)."""
    out_: dict[str, Any] = {}
    for key in sorted(flat):
        d = out_
        *parents, leaf = key.split(".")
        for p in parents:
            d = d.setdefault(p, {})
        d[leaf] = flat[key]
    return out_


def _call(node: Any, ex: Any, stop: Any, client: Any, request: Any, deadline: float) -> Any:
    if not spin_for(ex, max(0.0, deadline - time.monotonic()), stop, client.service_is_ready) \
            or not client.service_is_ready():
        return None
    future = client.call_async(request)
    spin_for(ex, max(0.0, deadline - time.monotonic()), stop, future.done)
    return future.result() if future.done() else None


def cmd_params(args: argparse.Namespace) -> int:
    """``msl-node params``: the node's parameters as YAML."""
    from rcl_interfaces.srv import GetParameters, ListParameters

    from msl_runtime.msgtypes import to_yaml

    name, ns = _split(args.node)
    full = full_name(name, ns)
    with cli_node("node", args.use_sim_time) as (node, ex, stop):
        deadline = time.monotonic() + args.timeout
        lister = node.create_client(ListParameters, f"{full}/list_parameters")
        getter = node.create_client(GetParameters, f"{full}/get_parameters")
        names = list(args.names)
        if not names:
            res = _call(node, ex, stop, lister, ListParameters.Request(), deadline)
            if res is None:
                err(PROG, f"no answer from '{full}/list_parameters' within {args.timeout} s "
                          "(unknown node, or it does not offer parameter services)")
                return EXIT_FAILURE
            names = sorted(res.result.names)
        res = _call(node, ex, stop, getter, GetParameters.Request(names=names), deadline)
        if res is None:
            err(PROG, f"no answer from '{full}/get_parameters' within {args.timeout} s")
            return EXIT_FAILURE
        values = {n: parameter_value(v) for n, v in zip(names, res.values, strict=True)}
        missing = [n for n, v in values.items() if v is None]
        if missing and args.names:
            err(PROG, f"'{full}' has no parameter(s) {missing}")
            return EXIT_FAILURE
        out(to_yaml({full: {"ros__parameters": nest(
            {k: v for k, v in values.items() if v is not None})}}).rstrip("\n"))
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``msl-node``; returns the exit code."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    return {"list": cmd_list, "info": cmd_info, "params": cmd_params}[args.verb](args)


if __name__ == "__main__":
    sys.exit(main())
