"""Errors of the bag tools (record, play, info, reindex)."""

from __future__ import annotations

from msl_sim.errors import MslError


class BagError(MslError):
    """A bag cannot be written, read or recovered (missing, corrupt, not a rosbag2 bag)."""


class DefinitionNotFoundError(BagError):
    """No ``.msg`` / ``.idl`` file for a message type under any ament prefix."""

    def __init__(self, type_name: str) -> None:
        self.type_name = type_name
        super().__init__(f"no message definition found for {type_name}")
