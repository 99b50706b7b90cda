"""The strategy registry: ``msl-mission --search NAME`` / ``msl-benchmark --strategies`` names.

Names equal :data:`msl_runtime.contract.SEARCH_STRATEGIES` (a test checks);
classes are imported on first use, so ``enn`` (from the evolved-agents work,
``msl_agents.search.enn.EnnStrategy``) costs nothing until it is asked for.
"""

from __future__ import annotations

import importlib

from msl_agents.search.base import SearchStrategy
from msl_runtime.errors import ConfigError

#: name -> "module:Class" of every strategy.
STRATEGIES: dict[str, str] = {
    "enn": "msl_agents.search.enn:EnnStrategy",
    "lawnmower": "msl_agents.search.lawnmower:LawnmowerStrategy",
    "random_walk": "msl_agents.search.random_walk:RandomWalkStrategy",
    "brw": "msl_agents.search.brw:BiasedRandomWalkStrategy",
    "gradient": "msl_agents.search.gradient:GradientStrategy",
    "pso": "msl_agents.search.pso:PsoStrategy",
    "gso": "msl_agents.search.gso:GsoStrategy",
    "frontier": "msl_agents.search.frontier:FrontierStrategy",
}


def names() -> tuple[str, ...]:
    """Every registered strategy name, in registry order."""
    return tuple(STRATEGIES)


def get(name: str) -> type[SearchStrategy]:
    """The strategy class of ``name``.

    Raises ``KeyError`` naming an unknown strategy and ``ImportError`` (with
    the module name) when its module is not installed yet.
    """
    if name not in STRATEGIES:
        raise KeyError(f"unknown search strategy {name!r}; known: {', '.join(STRATEGIES)}")
    module, cls = STRATEGIES[name].split(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise ImportError(f"strategy {name!r} needs {module}, which is not installed: "
                          f"{exc}") from exc
    return getattr(mod, cls)


def available(name: str) -> bool:
    """True when ``name``'s module can be imported."""
    try:
        get(name)
    except ImportError:
        return False
    return True


def unusable(name: str) -> str | None:
    """Why ``make(name)`` with default arguments would fail (``import: ...`` when the
    module is missing, ``config: ...`` when e.g. a policy file is missing), or None."""
    try:
        cls = get(name)
    except ImportError as exc:
        return f"import: {exc}"
    try:
        cls()
    except ConfigError as exc:
        return f"config: {exc}"
    return None


def make(name: str, **kwargs: object) -> SearchStrategy:
    """A new instance of strategy ``name`` with constructor arguments ``kwargs``."""
    return get(name)(**kwargs)
