"""The error hierarchy survives pickling (errors raised in worker processes)."""

from __future__ import annotations

import pickle

import pytest

from msl_runtime.errors import ConfigError, MapError, ParameterError


@pytest.mark.parametrize("cls", [ConfigError, ParameterError, MapError])
def test_config_errors_round_trip_through_pickle_with_field_message_and_origin(cls):
    err = pickle.loads(pickle.dumps(cls("sources[1].x", "must be finite", "world.yaml")))
    assert type(err) is cls
    assert (err.field, err.message, err.origin) == ("sources[1].x", "must be finite",
                                                    "world.yaml")
    assert str(err) == "world.yaml: sources[1].x: must be finite"
