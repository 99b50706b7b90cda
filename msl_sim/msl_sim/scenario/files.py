"""Finding scenario files: the shipped ones (installed share dir, then the source tree)."""

from __future__ import annotations

from pathlib import Path

from msl_sim.errors import ScenarioError


def _source_tree_dir() -> Path:
    # msl_sim/msl_sim/scenario/files.py -> msl_sim/scenarios
    return Path(__file__).resolve().parent.parent.parent / "scenarios"


def scenario_dirs() -> list[Path]:
    """Directories searched for shipped scenarios: the installed share dir, then the source tree."""
    dirs: list[Path] = []
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            dirs.append(Path(get_package_share_directory("msl_sim")) / "scenarios")
        except (PackageNotFoundError, ValueError):
            pass
    except ImportError:  # pragma: no cover - ament_index_python ships with the workspace
        pass
    src = _source_tree_dir()
    if src not in dirs:
        dirs.append(src)
    return [d for d in dirs if d.is_dir()]


def list_scenarios() -> list[str]:
    """Names of the shipped scenarios (file stems), sorted."""
    names: set[str] = set()
    for d in scenario_dirs():
        names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


def find_scenario(name_or_path: str | Path) -> Path:
    """Resolve an existing file path, or a shipped scenario name (``walls_30x20``).

    Raises :class:`ScenarioError` (field ``file``) when neither exists.
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    stem = p.name[:-5] if p.name.endswith(".yaml") else p.name
    if str(p.parent) in ("", "."):
        for d in scenario_dirs():
            cand = d / f"{stem}.yaml"
            if cand.is_file():
                return cand
    shipped = ", ".join(list_scenarios()) or "none found"
    raise ScenarioError(
        "file", f"no such file or shipped scenario (shipped: {shipped})", str(name_or_path)
    )
