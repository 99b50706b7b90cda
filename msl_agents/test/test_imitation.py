"""Imitation seeding of the ENN population: the teacher, the bounded fit, the seed points."""

from __future__ import annotations

import numpy as np
import pytest

from msl_agents.enn import Arch, Policy, forward, get_spec
from msl_agents.training.imitation import fit_weights, imitation_population, teacher_outputs
from msl_agents.training.train import TrainConfig, _parser, config_from_args
from msl_agents.training.worlds import sample_scenario
from msl_sim.world import World


def _inputs(**kw: float) -> np.ndarray:
    x = np.zeros(22)
    x[11:16] = 0.0  # visited look-ahead
    x[21] = 0.5  # moving
    for k, v in kw.items():
        x[int(k[1:])] = v
    return x


def test_teacher_turns_towards_the_frontier_and_speeds_up_only_on_course() -> None:
    left = _inputs(f16=np.sin(1.0), f17=np.cos(1.0), f18=0.5)
    ahead = _inputs(f16=0.0, f17=1.0, f18=0.5)
    right = _inputs(f16=np.sin(-0.2), f17=np.cos(-0.2), f18=0.5)
    o = teacher_outputs(np.stack([left, ahead, right]))
    assert o[0, 1] > 0.95 and o[0, 0] < 0.5  # full lock left, thrust 1
    assert o[1, 1] == pytest.approx(0.5) and o[1, 0] > 0.5  # straight on, thrust 2
    assert 0.5 > o[2, 1] > 0.05 and o[2, 0] > 0.5


def test_teacher_climbs_a_significant_gradient_unless_a_known_source_is_close() -> None:
    x = _inputs(f16=0.0, f17=1.0, f18=0.5, f5=0.4)
    x[0:5] = [0.4, 0.4, 0.45, 0.6, 0.8]  # rising to the left (ray 4: +90 deg)
    x[6:11] = np.clip(4 * (x[0:5] - 0.4), -1, 1)
    near = x.copy()
    near[19] = 0.8
    o = teacher_outputs(np.stack([x, near]))
    assert o[0, 1] > 0.95  # turns left, up the gradient
    assert o[1, 1] == pytest.approx(0.5)  # follows the frontier instead


def test_teacher_escapes_when_blocked() -> None:
    o = teacher_outputs(_inputs(f16=0.0, f17=1.0, f18=0.5, f21=-1.0)[None])
    assert o[0, 0] > 0.5 and o[0, 1] > 0.6


def test_bounded_fit_recovers_the_outputs_of_a_network() -> None:
    arch = Arch(22, 20)
    rng = np.random.default_rng(3)
    true = rng.uniform(-1, 1, arch.n_params)
    x = rng.uniform(-1, 1, (2000, 22))
    y = forward(arch, true, x)
    w0 = rng.uniform(-0.3, 0.3, arch.n_params)
    start = float(np.mean((forward(arch, w0, x) - y) ** 2))
    w, _ = fit_weights(arch, x, y, w0, iters=300)
    assert np.all(np.abs(w) <= 1.0)
    assert float(np.mean((forward(arch, w, x) - y) ** 2)) < 0.2 * start


def test_imitation_population_is_seeded_bounded_and_follows_the_teacher() -> None:
    spec = get_spec("frontier")
    arch = Arch(spec.n_inputs, 20)
    pol = Policy(arch, spec, np.zeros(arch.n_params), output_mapping="turn_slowdown")
    world = World(sample_scenario(5, "open"))
    a, st = imitation_population(pol, [world], 12.0, 6, np.random.default_rng(0), dagger=1)
    b, _ = imitation_population(pol, [world], 12.0, 6, np.random.default_rng(0), dagger=1)
    assert a.shape == (6, arch.n_params) and np.array_equal(a, b)
    assert np.all(np.abs(a) <= 1.0) and st["samples"] > 100
    assert not np.array_equal(a[0], a[1])


def test_thesis5_from_the_command_line_turns_imitation_off() -> None:
    cfg = config_from_args(_parser().parse_args(["--inputs", "thesis5"]))
    assert cfg.imitation_worlds == 0
    cfg.validate()
    with pytest.raises(ValueError, match="imitation_worlds"):
        TrainConfig(inputs="thesis5", imitation_worlds=2).validate()
    assert TrainConfig().output_mapping == "turn_slowdown"
