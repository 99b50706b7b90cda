"""The package structure holds: who may import whom, no circular imports, honest package.xml.

Static checks on the source tree (``ast``, no imports executed, no ROS graph):

* robot-side packages (msl_agents, msl_planner, msl_localization) never import
  ``msl_sim``, except their offline tools that run on the world model
  (training, the mission benchmark, the localization benchmark);
* ``msl_runtime`` imports no other project package but the messages;
  ``msl_sim`` imports no robot-side package (msl-mission starts them by name);
* no circular imports between the project's modules (module-level imports);
* every package.xml declares exactly the packages its modules import.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Python package -> (source dir, package.xml of the ROS package that installs it)
PACKAGES: dict[str, tuple[Path, Path]] = {
    "msl_runtime": (ROOT / "msl_interfaces/msl_runtime", ROOT / "msl_interfaces/package.xml"),
    "msl_sim": (ROOT / "msl_sim/msl_sim", ROOT / "msl_sim/package.xml"),
    "msl_agents": (ROOT / "msl_agents/msl_agents", ROOT / "msl_agents/package.xml"),
    "msl_planner": (ROOT / "msl_planner/msl_planner", ROOT / "msl_planner/package.xml"),
    "msl_localization": (ROOT / "msl_localization/msl_localization",
                         ROOT / "msl_localization/package.xml"),
}
ROBOT_SIDE = ("msl_agents", "msl_planner", "msl_localization")
#: Offline tools of robot-side packages that run on the simulator's world model.
OFFLINE_TOOLS = ("msl_agents.training", "msl_agents.train", "msl_agents.benchmark",
                 "msl_localization.locbench")

#: Import name -> package.xml dependency key (rosdep key or ROS package name).
DEPENDENCY_KEY = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib", "filterpy": "python3-filterpy",
    "mcap": "python3-mcap", "mcap_ros2": "python3-mcap", "tqdm": "python3-tqdm",
    "distributed": "python3-distributed", "dask": "python3-distributed",
    "hypothesis": "python3-hypothesis", "zstandard": "python3-zstandard",
    "numba": "python3-numba",
    "rclpy": "rclpy", "ament_index_python": "ament_index_python",
    "builtin_interfaces": "builtin_interfaces", "std_msgs": "std_msgs",
    "geometry_msgs": "geometry_msgs", "nav_msgs": "nav_msgs", "rosgraph_msgs": "rosgraph_msgs",
    "visualization_msgs": "visualization_msgs", "tf2_msgs": "tf2_msgs",
    "rosidl_runtime_py": "rosidl_runtime_py", "rosbag2_interfaces": "rosbag2_interfaces",
    "rcl_interfaces": "rcl_interfaces", "type_description_interfaces":
    "type_description_interfaces", "pymoo": "python3-pymoo", "psutil": "python3-psutil",
    "msl_interfaces": "msl_interfaces", "msl_runtime": "msl_interfaces", "msl_sim": "msl_sim",
    "msl_agents": "msl_agents",
    "msl_planner": "msl_planner", "msl_localization": "msl_localization",
}
#: Declared dependencies that no Python import shows (build tools, runtime-only).
NOT_IMPORTED_OK = {"rosidl_default_runtime", "python3-pytest"}
STDLIB = set(sys.stdlib_module_names)


def _modules(pkg: str) -> dict[str, Path]:
    src, _ = PACKAGES[pkg]
    out = {}
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src).with_suffix("")
        parts = [pkg, *rel.parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


ALL_MODULES: dict[str, Path] = {m: p for pkg in PACKAGES for m, p in _modules(pkg).items()}


def _imports(path: Path, module_level_only: bool) -> set[str]:
    """Absolute dotted names imported by a file (``from a.b import c`` gives a.b and a.b.c)."""
    tree = ast.parse(path.read_text(), str(path))
    nodes = tree.body if module_level_only else list(ast.walk(tree))
    if module_level_only:  # also imports inside module-level try/if blocks
        nodes = [n for top in tree.body for n in ast.walk(top)
                 if not isinstance(top, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)]
    out: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return out


def _top(name: str) -> str:
    return name.split(".")[0]


def _is_offline(module: str) -> bool:
    return any(module == t or module.startswith(t + ".") for t in OFFLINE_TOOLS)


def test_robot_side_modules_never_import_the_simulator():
    bad = []
    for pkg in ROBOT_SIDE:
        for mod, path in _modules(pkg).items():
            if _is_offline(mod):
                continue
            sim = sorted(i for i in _imports(path, module_level_only=False) if _top(i) == "msl_sim")
            if sim:
                bad.append(f"{mod} imports {sim[0]}")
    assert not bad, bad


def test_runtime_and_simulator_import_nothing_above_them():
    allowed = {"msl_runtime": {"msl_runtime", "msl_interfaces"},
               "msl_sim": {"msl_sim", "msl_runtime", "msl_interfaces"}}
    bad = []
    for pkg, ok in allowed.items():
        for mod, path in _modules(pkg).items():
            for name in _imports(path, module_level_only=False):
                if _top(name) in PACKAGES or _top(name) == "msl_interfaces":
                    if _top(name) not in ok:
                        bad.append(f"{mod} imports {name}")
    assert not bad, bad


def test_no_circular_imports_between_modules():
    graph: dict[str, set[str]] = {}
    for mod, path in ALL_MODULES.items():
        deps = set()
        for name in _imports(path, module_level_only=True):
            while name and name not in ALL_MODULES:  # a.b.func -> a.b
                name = name.rpartition(".")[0]
            if name and name != mod:
                deps.add(name)
        graph[mod] = deps
    # Tarjan's strongly connected components
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            # a package importing its own submodules in __init__ is not a cycle
            real = [m for m in comp if not any(o.startswith(m + ".") for o in comp)]
            if len(comp) > 1 and len(real) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    assert not cycles, cycles


def _declared(package_xml: Path) -> set[str]:
    root = ET.parse(package_xml).getroot()
    tags = ("depend", "exec_depend", "build_depend", "test_depend")
    return {e.text.strip() for t in tags for e in root.iter(t) if e.text}


def test_every_package_xml_declares_exactly_what_its_modules_import():
    problems = []
    by_xml: dict[Path, set[str]] = {}
    for pkg, (_, xml) in PACKAGES.items():
        keys = by_xml.setdefault(xml, set())
        for mod, path in _modules(pkg).items():
            for name in _imports(path, module_level_only=False):
                top = _top(name)
                if top in STDLIB or top == pkg:
                    continue
                if top not in DEPENDENCY_KEY:
                    problems.append(f"{mod}: unknown import {top!r} (add it to DEPENDENCY_KEY)")
                    continue
                keys.add(DEPENDENCY_KEY[top])
    for xml, used in by_xml.items():
        own = ET.parse(xml).getroot().findtext("name")
        used.discard(own)
        declared = _declared(xml)
        missing = used - declared
        unused = declared - used - NOT_IMPORTED_OK
        if xml.parent.name == "msl_interfaces":  # message generation deps are build deps
            unused -= {"std_msgs", "geometry_msgs", "rosidl_default_generators", "ament_cmake",
                       "ament_cmake_python"}
        if missing:
            problems.append(f"{xml.relative_to(ROOT)} misses {sorted(missing)}")
        if unused:
            problems.append(f"{xml.relative_to(ROOT)} declares unused {sorted(unused)}")
    assert not problems, problems
