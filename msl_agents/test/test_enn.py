"""ENN core: batched network, output mapping, input specs, frontier field, policy file, strategy."""

from __future__ import annotations

import json

import numpy as np
import pytest

from msl_agents.enn import (
    Arch,
    FeatureExtractor,
    Policy,
    PolicyError,
    conc_scale,
    forward,
    get_spec,
    load_policy,
    outputs_to_command,
    parse_policy,
    save_policy,
)
from msl_agents.enn.inputs import FrontierField
from msl_agents.search.base import RaySpec, RobotLimits, SearchEnv, SearchObs
from msl_agents.search.enn import EnnStrategy
from msl_runtime.grid import GridMap

RAYS = np.radians([-90.0, -45.0, 0.0, 45.0, 90.0])


def test_thesis_network_has_162_weights() -> None:
    assert Arch(5, 20, 2).n_params == 5 * 20 + 20 + 20 * 2 + 2 == 162
    assert get_spec("thesis5").n_inputs == 5


def test_batched_forward_equals_one_network_at_a_time() -> None:
    rng = np.random.default_rng(0)
    arch = Arch(7, 20, 2)
    w = rng.uniform(-1, 1, (4, arch.n_params))
    x = rng.uniform(-1, 1, (4, 3, 2, 7))  # P policies x W worlds x R robots x F
    out = forward(arch, w, x)
    assert out.shape == (4, 3, 2, 2)
    for p in range(4):
        w1, b1, w2, b2 = arch.unpack(w[p : p + 1])
        h = 1 / (1 + np.exp(-(x[p] @ w1[0] + b1[0])))
        ref = 1 / (1 + np.exp(-(h @ w2[0] + b2[0])))
        assert np.allclose(out[p], ref)
        assert np.allclose(forward(arch, w[p], x[p]), ref)


def test_output_mapping_switches_thrust_and_scales_yaw() -> None:
    out = np.array([[0.2, 0.5], [0.9, 1.0], [0.51, 0.0]])
    cmd = outputs_to_command(out, 0.5, 1.5, 1.0)
    assert np.allclose(cmd, [[0.5, 0.0], [1.5, 1.0], [1.5, -1.0]])


def test_turn_slowdown_mapping_slows_down_in_sharp_turns_only() -> None:
    out = np.array([[0.9, 0.5], [0.9, 1.0], [0.2, 0.0], [0.2, 0.75]])
    cmd = outputs_to_command(out, 0.5, 1.5, 1.0, "turn_slowdown")
    assert np.allclose(cmd, [[1.5, 0.0], [0.15, 1.0], [0.05, -1.0], [0.5 * 0.55, 0.5]])
    with pytest.raises(ValueError, match="unknown output mapping"):
        outputs_to_command(out, 0.5, 1.5, 1.0, "nope")


def test_concentration_scaling_is_monotone_and_floored() -> None:
    c = np.array([0.0, 0.02, 0.03, 0.1, 0.5, 1.0, 3.0, np.nan])
    s = conc_scale(c, noise_std=0.01)  # floor 0.03
    assert s[0] == s[1] == s[2] == 0.0
    assert np.all(np.diff(s[2:7]) > 0) or s[6] == 1.0
    assert s[5] == pytest.approx(1.0) and s[6] == 1.0 and np.isnan(s[7])


def _free(rows: int = 5, cols: int = 7) -> np.ndarray:
    return np.ones((rows, cols), dtype=bool)


def test_frontier_distance_goes_around_walls_and_never_cuts_corners() -> None:
    free = _free()
    free[1:, 3] = False  # wall in column 3, open only at row 0
    ff = FrontierField(free, max_range=40)
    unv = np.zeros((1, 5, 7), dtype=bool)
    unv[0, 4, 6] = True  # top-right corner
    d = ff.distance(unv)
    assert d[0, 4, 6] == 0
    # from the top-left corner the path goes down to row 0, through the gap, up again
    assert d[0, 4, 0] == 10  # (0,4) (1,3) (2,2) (2,1) (2,0) (3,0) (4,0) (5,1) (6,2) (6,3) (6,4)
    assert d[0, 1, 3] > 1000  # obstacle
    # a diagonal gap between two obstacles touching at a corner is closed
    g = _free(3, 3)
    g[0, 1] = g[1, 0] = False
    ff2 = FrontierField(g)
    u2 = np.zeros((1, 3, 3), dtype=bool)
    u2[0, 0, 0] = True
    assert ff2.distance(u2)[0, 1, 1] > 1000


def test_frontier_direction_points_along_the_shortest_path() -> None:
    free = _free()
    ff = FrontierField(free)
    unv = np.zeros((1, 5, 7), dtype=bool)
    unv[0, 2, 6] = True
    d = ff.distance(unv)
    vec, dist = ff.direction(d, np.array([[0, 2]]), np.array([0]))
    assert np.allclose(vec[0], [1.0, 0.0]) and dist[0] == 6
    none = ff.direction(ff.distance(np.zeros((1, 5, 7), bool)), np.array([[0, 2]]),
                        np.array([0]))
    assert np.all(none[0] == 0) and np.isinf(none[1][0])


def _extractor(spec: str) -> FeatureExtractor:
    return FeatureExtractor(get_spec(spec), _free(6, 8), 1.0, RAYS, 1.5, 0.01, 0.15, 0.1)


def _obs_arrays(w: int = 2, r: int = 2):
    rng = np.random.default_rng(3)
    pose = np.zeros((w, r, 3))
    pose[..., 0] = rng.uniform(1, 7, (w, r))
    pose[..., 1] = rng.uniform(1, 5, (w, r))
    pose[..., 2] = rng.uniform(-3, 3, (w, r))
    rays = rng.uniform(0, 1, (w, r, 5))
    obst = np.zeros((w, r, 5), dtype=bool)
    obst[0, 0, 2] = True
    rays[obst] = np.nan
    centre = rng.uniform(0, 1, (w, r))
    cov = np.full((w, 1, 6, 8), -1, dtype=np.int8)
    cov[:, :, :, :4] = 0
    known = np.full((w, 1, 2), np.nan)
    known[0::2] = 2.0  # a known source in the even worlds
    return pose, rays, obst, centre, cov, known


def test_thesis5_inputs_are_the_scaled_rays_with_obstacles_at_minus_one() -> None:
    pose, rays, obst, centre, cov, known = _obs_arrays()
    x = _extractor("thesis5")(0.0, pose, rays, obst, centre)
    assert x.shape == (2, 2, 5)
    assert x[0, 0, 2] == -1.0
    free = ~obst
    assert np.allclose(x[free], conc_scale(rays, 0.01)[free])
    assert np.all((x[free] >= 0) & (x[free] <= 1))


def test_frontier_inputs_with_a_shared_map_equal_per_robot_copies() -> None:
    pose, rays, obst, centre, cov, known = _obs_arrays()
    a = _extractor("frontier")(0.0, pose, rays, obst, centre, cov, known)
    b = _extractor("frontier")(0.0, pose, rays, obst, centre,
                               np.repeat(cov, 2, axis=1).copy(), known)
    assert a.shape == (2, 2, get_spec("frontier").n_inputs)
    assert np.allclose(a, b)
    assert np.all(np.abs(a) <= 1.0 + 1e-12)
    assert np.all(a[1, :, 19] == 0.0)  # no known source in world 1
    assert np.all(a[0, :, 19] > 0.0)


def _policy(spec: str = "frontier", seed: int = 0) -> Policy:
    sp = get_spec(spec)
    arch = Arch(sp.n_inputs)
    w = np.random.default_rng(seed).uniform(-1, 1, arch.n_params)
    return Policy(arch, sp, w, objectives={"homing": 0.5, "exploration": 0.7},
                  training={"seed": seed}, project_version="0.1.0")


def test_policy_file_round_trips(tmp_path) -> None:
    pol = _policy()
    p = save_policy(pol, tmp_path / "p.json")
    back = load_policy(p)
    assert back.spec == pol.spec and back.arch == pol.arch
    assert np.array_equal(back.weights, pol.weights)
    assert back.training == {"seed": 0} and back.objectives["homing"] == 0.5


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.update(weights=d["weights"][:-1]), "weights"),
        (lambda d: d.update(weights=[2.0] * len(d["weights"])), "weights"),
        (lambda d: d["input_spec"].update(version=99), "input_spec"),
        (lambda d: d["input_spec"].update(name="nope"), "input_spec"),
        (lambda d: d["architecture"].update(inputs=5), "architecture.inputs"),
        (lambda d: d.update(format="other"), "format"),
        (lambda d: d.pop("architecture"), "architecture"),
        (lambda d: d.update(format_version=3), "format_version"),
        (lambda d: d["output_mapping"].update(name="reverse"), "output_mapping.name"),
        (lambda d: d.pop("output_mapping"), "output_mapping"),
    ],
)
def test_bad_policy_documents_name_the_field(edit, field) -> None:
    doc = _policy().to_json()
    edit(doc)
    with pytest.raises(PolicyError) as err:
        parse_policy(json.loads(json.dumps(doc)), "p.json")
    assert err.value.field == field


def test_format_1_policy_files_still_load_with_the_thrust2_fixed_mapping() -> None:
    doc = _policy().to_json()
    doc.update(format_version=1, output_mapping="thrust: o0 > 0.5 -> thrust2 else thrust1; "
               "yaw: (2*o1 - 1)*max_omega")
    pol = parse_policy(json.loads(json.dumps(doc)), "old.json")
    assert pol.output_mapping == "thrust2_fixed"
    new = _policy()
    new.output_mapping = "turn_slowdown"
    assert parse_policy(json.loads(json.dumps(new.to_json()))).output_mapping == "turn_slowdown"


def test_unreadable_policy_file_is_a_policy_error(tmp_path) -> None:
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(PolicyError, match="invalid JSON"):
        load_policy(tmp_path / "bad.json")
    with pytest.raises(PolicyError, match="cannot read"):
        load_policy(tmp_path / "missing.json")


def test_shipped_default_policy_loads() -> None:
    pol = load_policy()
    assert pol.weights.shape == (pol.arch.n_params,)
    assert pol.training.get("seed") is not None and pol.project_version


def _env(w: int, r: int) -> SearchEnv:
    grid = GridMap(~_free(6, 8), 1.0)
    return SearchEnv(grid, RobotLimits(0.5, 1.5, 1.0, 0.1, 0.2), RaySpec(RAYS, 1.5, 0.01),
                     w, r, tuple(range(r)), r)


def test_strategy_runs_one_policy_per_block_of_worlds_and_idles_inactive_robots() -> None:
    pose, rays, obst, centre, cov, known = _obs_arrays(w=4, r=2)
    pols = np.stack([_policy(seed=s).weights for s in range(2)])
    strat = EnnStrategy(_policy(), weights=pols, homing=False)  # the networks alone
    strat.reset(_env(4, 2), np.random.default_rng(0))
    active = np.ones((4, 2), dtype=bool)
    active[3, 1] = False
    cmd = strat.act(SearchObs(0.0, pose, rays, obst, centre, cov, known, active))
    assert cmd.shape == (4, 2, 2)
    assert np.all(cmd[3, 1] == 0.0)
    assert np.all(np.isin(cmd[active][:, 0], [0.5, 1.5]))
    assert np.all(np.abs(cmd[..., 1]) <= 1.0)
    # worlds 0-1 use policy 0, worlds 2-3 policy 1: world 2 run alone with policy 1 agrees
    one = EnnStrategy(_policy(seed=1), homing=False)
    one.reset(_env(1, 2), np.random.default_rng(0))
    sl = slice(2, 3)
    c1 = one.act(SearchObs(0.0, pose[sl], rays[sl], obst[sl], centre[sl], cov[sl], known[sl],
                           active[sl]))
    assert np.allclose(c1[0], cmd[2])
