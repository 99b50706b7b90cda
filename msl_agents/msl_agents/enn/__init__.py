"""The evolved neural search agent (ENN, §5.4 / §6.2): network, input specs, policy file.

Pure numpy, no rclpy. :mod:`~msl_agents.enn.net` is the batched network,
:mod:`~msl_agents.enn.inputs` the named, versioned input specs and
:mod:`~msl_agents.enn.policy` the policy file. The search strategy that drives
robots with a policy is :class:`msl_agents.search.enn.EnnStrategy`; training
is ``msl-train`` (:mod:`msl_agents.training`).
"""

from msl_agents.enn.inputs import INPUT_SPECS, FeatureExtractor, InputSpec, conc_scale, get_spec
from msl_agents.enn.net import Arch, forward, outputs_to_command
from msl_agents.enn.policy import (
    Policy,
    PolicyError,
    default_policy_path,
    load_policy,
    parse_policy,
    save_policy,
)

__all__ = [
    "INPUT_SPECS",
    "Arch",
    "FeatureExtractor",
    "InputSpec",
    "Policy",
    "PolicyError",
    "conc_scale",
    "default_policy_path",
    "forward",
    "get_spec",
    "load_policy",
    "outputs_to_command",
    "parse_policy",
    "save_policy",
]
