"""The ENN policy file: one trained network as JSON (format ``msl-enn-policy`` v2).

::

    {
      "format": "msl-enn-policy", "format_version": 2,
      "architecture": {"inputs": F, "hidden": 20, "outputs": 2, "activation": "sigmoid",
                       "weight_bound": 1.0,
                       "layout": "W1[inputs][hidden], b1[hidden], W2[hidden][outputs], ..."},
      "input_spec": {"name": "frontier", "version": 1, "features": [...]},
      "output_mapping": {"name": "turn_slowdown", "description": "..."},
      "weights": [D numbers],
      "objectives": {"homing": ..., "exploration": ...},      # training values (higher = better)
      "selection": {...},                                      # how this member was picked
      "training": {...},                                       # msl-train config, seed, ...
      "project_version": "0.1.0"
    }

Format 1 (the first round's files) had a description string as
``output_mapping`` and always meant the ``thrust2_fixed`` mapping; such files
still load (as ``thrust2_fixed``). Format 2 names the mapping
(:data:`msl_agents.enn.net.OUTPUT_MAPPINGS`); an unknown name is refused.

:func:`load_policy` validates everything a node needs and raises
:class:`PolicyError` (a :class:`~msl_runtime.errors.ConfigError`, exit code 2)
naming the offending field.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.enn.inputs import InputSpec, get_spec
from msl_agents.enn.net import OUTPUT_MAPPINGS, Arch
from msl_runtime.errors import ConfigError

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "Policy",
    "PolicyError",
    "default_policy_path",
    "load_policy",
    "project_version",
    "save_policy",
    "source_policy_path",
]

FORMAT = "msl-enn-policy"
FORMAT_VERSION = 2
READABLE_FORMAT_VERSIONS = (1, 2)
LAYOUT = "W1[inputs][hidden], b1[hidden], W2[hidden][outputs], b2[outputs]"
DEFAULT_POLICY = "enn_default.json"


class PolicyError(ConfigError):
    """A policy file is unusable; ``field`` names the JSON field."""


@dataclass
class Policy:
    """A trained network and what it was trained with."""

    arch: Arch
    spec: InputSpec
    weights: np.ndarray  # (D,)
    objectives: dict[str, float] = field(default_factory=dict)
    selection: dict[str, Any] = field(default_factory=dict)
    training: dict[str, Any] = field(default_factory=dict)
    project_version: str = ""
    output_mapping: str = "thrust2_fixed"  # a key of OUTPUT_MAPPINGS

    def to_json(self) -> dict[str, Any]:
        """The JSON document (module doc)."""
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "architecture": {
                "inputs": self.arch.n_inputs,
                "hidden": self.arch.n_hidden,
                "outputs": self.arch.n_outputs,
                "activation": "sigmoid",
                "weight_bound": self.arch.bound,
                "layout": LAYOUT,
            },
            "input_spec": {"name": self.spec.name, "version": self.spec.version,
                           "features": list(self.spec.features)},
            "output_mapping": {"name": self.output_mapping,
                               "description": OUTPUT_MAPPINGS[self.output_mapping]},
            "weights": [float(v) for v in self.weights],
            "objectives": {k: float(v) for k, v in self.objectives.items()},
            "selection": self.selection,
            "training": self.training,
            "project_version": self.project_version,
        }


def project_version() -> str:
    """Version of the installed msl_agents distribution ("unknown" if not installed)."""
    try:
        from importlib.metadata import version

        return version("msl_agents")
    except Exception:
        return "unknown"


def save_policy(policy: Policy, path: str | Path) -> Path:
    """Write ``policy`` as JSON (atomically); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_suffix(p.suffix + ".tmp")
    tmp.write_text(json.dumps(policy.to_json(), indent=1, allow_nan=False) + "\n")
    tmp.replace(p)
    return p


def _get(d: dict, key: str, where: str, origin: str) -> Any:
    if not isinstance(d, dict) or key not in d:
        raise PolicyError(f"{where}{key}", "is required", origin)
    return d[key]


def _int(v: Any, fld: str, origin: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise PolicyError(fld, f"must be a positive integer, got {v!r}", origin)
    return v


def parse_policy(doc: Any, origin: str = "") -> Policy:
    """Validate a decoded policy document; raises :class:`PolicyError`."""
    if not isinstance(doc, dict):
        raise PolicyError("(root)", "a policy file must be a JSON object", origin)
    if doc.get("format") != FORMAT:
        raise PolicyError("format", f"must be {FORMAT!r}, got {doc.get('format')!r}", origin)
    fv = doc.get("format_version")
    if isinstance(fv, bool) or fv not in READABLE_FORMAT_VERSIONS:
        raise PolicyError("format_version", f"must be one of {READABLE_FORMAT_VERSIONS}, got "
                          f"{fv!r}", origin)
    mapping = "thrust2_fixed"
    if fv >= 2:
        om = _get(doc, "output_mapping", "", origin)
        name = _get(om, "name", "output_mapping.", origin)
        if name not in OUTPUT_MAPPINGS:
            raise PolicyError("output_mapping.name", f"unknown mapping {name!r}; known: "
                              f"{', '.join(OUTPUT_MAPPINGS)}", origin)
        mapping = name
    a = _get(doc, "architecture", "", origin)
    n_in = _int(_get(a, "inputs", "architecture.", origin), "architecture.inputs", origin)
    n_h = _int(_get(a, "hidden", "architecture.", origin), "architecture.hidden", origin)
    n_o = _int(_get(a, "outputs", "architecture.", origin), "architecture.outputs", origin)
    if n_o != 2:
        raise PolicyError("architecture.outputs", f"must be 2 (thrust, yaw), got {n_o}", origin)
    if a.get("activation", "sigmoid") != "sigmoid":
        raise PolicyError("architecture.activation", "only 'sigmoid' is implemented", origin)
    bound = a.get("weight_bound", 1.0)
    if isinstance(bound, bool) or not isinstance(bound, int | float) or not bound > 0:
        raise PolicyError("architecture.weight_bound", f"must be > 0, got {bound!r}", origin)
    s = _get(doc, "input_spec", "", origin)
    try:
        spec = get_spec(_get(s, "name", "input_spec.", origin), s.get("version"))
    except KeyError as exc:
        raise PolicyError("input_spec", str(exc.args[0]), origin) from None
    if spec.n_inputs != n_in:
        raise PolicyError("architecture.inputs", f"is {n_in} but input spec {spec.name!r} has "
                          f"{spec.n_inputs} features", origin)
    arch = Arch(n_in, n_h, n_o, float(bound))
    w = _get(doc, "weights", "", origin)
    if not isinstance(w, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in w
    ):
        raise PolicyError("weights", "must be a list of finite numbers", origin)
    if len(w) != arch.n_params:
        raise PolicyError("weights", f"has {len(w)} numbers, the architecture needs "
                          f"{arch.n_params}", origin)
    wa = np.asarray(w, dtype=float)
    if np.any(np.abs(wa) > arch.bound + 1e-9):
        raise PolicyError("weights", f"must lie in [-{arch.bound:g}, {arch.bound:g}]", origin)
    return Policy(
        arch=arch,
        spec=spec,
        weights=wa,
        objectives=dict(doc.get("objectives") or {}),
        selection=dict(doc.get("selection") or {}),
        training=dict(doc.get("training") or {}),
        project_version=str(doc.get("project_version", "")),
        output_mapping=mapping,
    )


def load_policy(path: str | Path | None = None) -> Policy:
    """Read and validate a policy file (default: the shipped one)."""
    p = Path(path) if path else default_policy_path()
    origin = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise PolicyError("file", f"cannot read: {exc.strerror or exc}", origin) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PolicyError("file", f"invalid JSON at line {exc.lineno}: {exc.msg}", origin) from None
    return parse_policy(doc, origin)


def source_policy_path() -> Path:
    """Where the shipped default policy lives in the source tree (``msl_agents/policies``)."""
    return Path(__file__).resolve().parents[2] / "policies" / DEFAULT_POLICY


def default_policy_path() -> Path:
    """The shipped default policy: the package share folder, else the source tree."""
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            p = Path(get_package_share_directory("msl_agents")) / "policies" / DEFAULT_POLICY
            if p.is_file():
                return p
        except (PackageNotFoundError, ValueError):
            pass
    except ImportError:  # pragma: no cover - ament_index_python ships with the workspace
        pass
    return source_policy_path()
