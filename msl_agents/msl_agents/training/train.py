"""``msl-train``: evolve the ENN search agents with NSGA-II on generated worlds.

    msl-train [--out DIR] [--seed N] [--inputs frontier|thesis5] [--quick]
              [--population N] [--generations N] [--worlds N] [--episode S]
              [--variation sbx|hybrid] [--output-mapping NAME] [--imitation-worlds N]
              [--workers N] [--scheduler ADDRESS] [--no-resume] [--install]

Unless ``--imitation-worlds 0``, half of the initial population is seeded by
imitation of a frontier-following teacher (:mod:`.imitation`).

Each generation g draws ``--worlds`` fresh worlds (:mod:`.worlds`, stream
1 + g of the run seed), evaluates the current population *and* its offspring
as teams (all members on one batch simulation per world; :mod:`.rollout`),
and keeps the best N by NSGA-II (:mod:`.nsga`). Objectives: homing (eq. 5.1)
and exploration (eq. 5.2), both maximised, averaged over the worlds.

At the end every member of the final first front is run on ``--validation``
held-out validation worlds (stream 0) and scored by the mission-level rule
(docs/agents.md): ``score = mean found fraction − 0.5 · mean(t_all / T)``,
t_all the time until the team had found every source (T if it did not), T
the episode length. The best-scoring member is deployed (ties: the knee of
the front). Outputs in ``--out``: ``policy.json`` (the deployed member),
``front.csv`` (the whole front with objectives and validation scores),
``front_weights.npz``, ``pareto.png`` (Figs. 5.18–5.21 style),
``fitness.csv`` and ``fitness.md`` (fitness per generation, Tables 5.1–5.5
style) and ``checkpoint.npz`` (resumable: a rerun with the same arguments
continues where it stopped and reproduces the uninterrupted run exactly).

Evaluations go through a ``concurrent.futures.Executor``: a local process
pool of ``--workers`` processes, or with ``--scheduler ADDRESS`` a Dask
distributed cluster (``distributed.Client(ADDRESS).get_executor()``).
The same seed gives the same front, whatever the executor.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import shutil
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from msl_agents.enn.inputs import INPUT_SPECS, get_spec
from msl_agents.enn.net import OUTPUT_MAPPINGS, Arch
from msl_agents.enn.policy import Policy, project_version, save_policy, source_policy_path
from msl_agents.optim import Problem, SBXPolynomial
from msl_agents.optim.nsga2 import non_dominated_sort
from msl_agents.training.evaluation import TaskSpec, evaluate_task
from msl_agents.training.nsga import HybridVariation, ReevalNSGA2
from msl_agents.training.worlds import world_seed
from msl_runtime.errors import EXIT_INVALID_INPUT

__all__ = ["TrainConfig", "main", "select_member", "train"]

VALIDATION_STREAM = 0
IMITATION_STREAM = 20_000


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines a training run (stored in the policy file)."""

    seed: int = 1
    inputs: str = "frontier"
    hidden: int = 20
    population: int = 24
    generations: int = 12
    worlds: int = 3  # fresh training worlds per generation
    episode: float = 100.0  # s, cap on each training episode (dt 0.2 s worlds: 500 ticks)
    validation: int = 8  # held-out validation worlds for picking the deployed member
    validation_episode: float = 200.0  # s, cap (the world's max_time if smaller)
    variation: str = "sbx"  # sbx | hybrid
    family: str | None = None  # None: every family
    output_mapping: str = "turn_slowdown"  # msl_agents.enn.net.OUTPUT_MAPPINGS
    imitation_worlds: int = 4  # training-stream worlds to fit the teacher on (0: no seeding)
    imitation_share: float = 0.5  # share of the initial population seeded by imitation
    imitation_episode: float = 150.0  # s, cap on each recording episode

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.inputs not in INPUT_SPECS:
            raise ValueError(f"inputs: unknown input spec {self.inputs!r}")
        if self.variation not in ("sbx", "hybrid"):
            raise ValueError(f"variation: must be sbx or hybrid, got {self.variation!r}")
        for name, lo in (("population", 4), ("generations", 0), ("worlds", 1), ("hidden", 1),
                         ("validation", 1)):
            if int(getattr(self, name)) < lo:
                raise ValueError(f"{name}: must be >= {lo}, got {getattr(self, name)}")
        if self.population % 2:
            raise ValueError(f"population: must be even, got {self.population}")
        if not self.episode > 0 or not self.validation_episode > 0:
            raise ValueError("episode: must be > 0")
        if self.output_mapping not in OUTPUT_MAPPINGS:
            raise ValueError(f"output_mapping: unknown mapping {self.output_mapping!r}")
        if self.imitation_worlds < 0 or not 0.0 < self.imitation_share <= 1.0:
            raise ValueError("imitation_worlds: must be >= 0 and imitation_share in (0, 1]")
        if self.imitation_worlds and self.inputs != "frontier":
            raise ValueError("imitation_worlds: imitation seeding needs --inputs frontier")


QUICK = TrainConfig(population=8, generations=2, worlds=1, episode=15.0, validation=1,
                    validation_episode=20.0, imitation_worlds=1, imitation_episode=15.0)


def _hash(x: np.ndarray) -> str:
    return hashlib.sha1(np.ascontiguousarray(x, dtype=np.float64).tobytes()).hexdigest()


def _evaluate(ex: Executor, tasks: list[TaskSpec], x: np.ndarray) -> list[dict[str, Any]]:
    futs = [ex.submit(evaluate_task, t, x) for t in tasks]
    return [f.result() for f in futs]


def _generation_tasks(cfg: TrainConfig, call: int) -> list[TaskSpec]:
    return [
        TaskSpec(world_seed(cfg.seed, 1 + call, k), cfg.family, cfg.inputs, cfg.hidden,
                 cfg.episode, world_seed(cfg.seed, 10_000 + call, k),
                 output_mapping=cfg.output_mapping)
        for k in range(cfg.worlds)
    ]


def _objectives(results: list[dict[str, Any]]) -> np.ndarray:
    """(B, 2) to minimise: −mean homing, −mean exploration over the worlds."""
    h = np.mean([r["homing"] for r in results], axis=0)
    e = np.mean([r["exploration"] for r in results], axis=0)
    return -np.stack([h, e], axis=1)


def mission_score(results: list[dict[str, Any]]) -> np.ndarray:
    """(B,) validation score: mean found fraction − 0.5·mean(t_all / T) (t_all = T if not all)."""
    ff = np.mean([r["found_fraction"] for r in results], axis=0)
    tt = np.mean([np.minimum(r["all_found_t"], r["episode_s"]) / r["episode_s"]
                  for r in results], axis=0)
    return ff - 0.5 * tt


def knee_index(f: np.ndarray) -> int:
    """The knee of a 2-objective front (minimisation): the member farthest from the
    line through the two extremes, after normalising each objective to [0, 1]."""
    if f.shape[0] <= 2:
        return 0
    lo, hi = f.min(axis=0), f.max(axis=0)
    g = (f - lo) / np.where(hi > lo, hi - lo, 1.0)
    a, b = g[np.argmin(g[:, 0])], g[np.argmin(g[:, 1])]
    d = b - a
    n = np.hypot(*d)
    if n == 0:
        return 0
    dist = np.abs(d[0] * (g[:, 1] - a[1]) - d[1] * (g[:, 0] - a[0])) / n
    return int(np.argmax(dist))


def select_member(score: np.ndarray, f: np.ndarray) -> int:
    """Deployed member: best validation score; ties (within 1e-9) go to the one nearest
    the knee of the front."""
    best = np.flatnonzero(score >= score.max() - 1e-9)
    if best.size == 1:
        return int(best[0])
    k = knee_index(f)
    lo, hi = f.min(axis=0), f.max(axis=0)
    g = (f - lo) / np.where(hi > lo, hi - lo, 1.0)
    return int(best[np.argmin(np.hypot(*(g[best] - g[k]).T))])


class _Checkpoint:
    """The told batches of a run, enough to replay the optimizer exactly."""

    def __init__(self, path: Path, cfg: TrainConfig) -> None:
        self.path = path
        self.cfg_json = json.dumps(asdict(cfg), sort_keys=True)
        self.values: list[np.ndarray] = []
        self.hashes: list[str] = []
        self.stats: list[dict[str, float]] = []

    def load(self) -> bool:
        if not self.path.is_file():
            return False
        with np.load(self.path, allow_pickle=False) as z:
            if str(z["config"]) != self.cfg_json:
                return False
            n = int(z["n"])
            self.values = [z[f"f{i}"] for i in range(n)]
            self.hashes = [str(h) for h in z["hashes"]]
            self.stats = json.loads(str(z["stats"]))
        return True

    def save(self) -> None:
        arrays = {f"f{i}": v for i, v in enumerate(self.values)}
        tmp = self.path.with_suffix(".tmp.npz")
        np.savez(tmp, config=self.cfg_json, n=len(self.values),
                 hashes=np.array(self.hashes), stats=json.dumps(self.stats), **arrays)
        tmp.replace(self.path)


def _imitation_seed(cfg: TrainConfig, arch: Arch, spec: Any) -> tuple[np.ndarray | None,
                                                                      dict[str, float]]:
    """NSGA-II's initial points from imitation (:mod:`.imitation`), or (None, {})."""
    if not cfg.imitation_worlds:
        return None, {}
    from msl_agents.training.evaluation import world_for
    from msl_agents.training.imitation import imitation_population

    worlds = [world_for(world_seed(cfg.seed, IMITATION_STREAM, k), cfg.family)
              for k in range(cfg.imitation_worlds)]
    n = max(1, round(cfg.imitation_share * cfg.population))
    pol = Policy(arch, spec, np.zeros(arch.n_params), output_mapping=cfg.output_mapping)
    pts, st = imitation_population(pol, worlds, cfg.imitation_episode, n,
                                   np.random.default_rng([cfg.seed, IMITATION_STREAM]))
    return pts, {"imitation_samples": st["samples"], "imitation_loss": st["loss"]}


def _make_executor(workers: int, scheduler: str | None) -> tuple[Executor, Any]:
    if scheduler:
        from distributed import Client

        client = Client(scheduler)
        return client.get_executor(), client
    return ProcessPoolExecutor(max_workers=max(1, workers)), None


def train(
    cfg: TrainConfig,
    out: Path,
    workers: int = 2,
    scheduler: str | None = None,
    executor: Executor | None = None,
    resume: bool = True,
    progress: bool = True,
) -> dict[str, Any]:
    """Run a training (module doc); returns a summary dict (also in ``out/summary.json``)."""
    cfg.validate()
    t0 = time.perf_counter()  # wall time of the whole run (imitation seeding included)
    out.mkdir(parents=True, exist_ok=True)
    spec = get_spec(cfg.inputs)
    arch = Arch(spec.n_inputs, cfg.hidden)
    d = arch.n_params
    problem = Problem(lambda x: np.zeros((x.shape[0], 2)), -np.ones(d) * arch.bound,
                      np.ones(d) * arch.bound, n_obj=2, name="enn")
    variation = HybridVariation() if cfg.variation == "hybrid" else SBXPolynomial()
    initial, imitation = _imitation_seed(cfg, arch, spec)
    alg = ReevalNSGA2(pop_size=cfg.population, variation=variation, initial=initial)
    alg.setup(problem, np.random.default_rng(cfg.seed))
    ck = _Checkpoint(out / "checkpoint.npz", cfg)
    replayed = 0
    if resume and ck.load():
        for h, f in zip(ck.hashes, ck.values, strict=True):
            x = alg.ask()
            if _hash(x) != h:
                raise RuntimeError("checkpoint does not match this code/config; use --no-resume")
            alg.tell(x, f)
            replayed += 1
    else:
        ck = _Checkpoint(out / "checkpoint.npz", cfg)
    own = None
    if executor is None:
        executor, own = _make_executor(workers, scheduler)
        own = own or executor
    total_calls = cfg.generations + 1
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total_calls, initial=replayed, desc="msl-train", unit="gen",
                   file=sys.stderr)
    n_evals = 0
    try:
        for call in range(replayed, total_calls):
            x = alg.ask()
            tasks = _generation_tasks(cfg, call)
            tc = time.perf_counter()
            res = _evaluate(executor, tasks, x)
            dt = time.perf_counter() - tc
            f = _objectives(res)
            n_evals += x.shape[0] * len(tasks)
            ff = np.mean([r["found_fraction"] for r in res], axis=0)
            rep = np.sum([r["reports"] for r in res], axis=0)
            tru = np.sum([r["true_reports"] for r in res], axis=0)
            alg.tell(x, f)
            pv = alg.values
            stat = {
                "generation": call,
                "best_homing": float(-pv[:, 0].min()),
                "mean_homing": float(-pv[:, 0].mean()),
                "best_exploration": float(-pv[:, 1].min()),
                "mean_exploration": float(-pv[:, 1].mean()),
                "front_size": int(np.sum(non_dominated_sort(pv) == 0)),
                "best_found_fraction": float(ff.max()),
                "mean_found_fraction": float(ff.mean()),
                "precision": float(tru.sum() / max(rep.sum(), 1.0)),
                "evaluations": int(x.shape[0] * len(tasks)),
                "eval_wall_s": dt,
                "team_episodes_per_s": x.shape[0] * len(tasks) / max(dt, 1e-9),
            }
            ck.values.append(f)
            ck.hashes.append(_hash(x))
            ck.stats.append(stat)
            ck.save()
            if bar is not None:
                bar.set_postfix(homing=f"{stat['best_homing']:.3f}",
                                expl=f"{stat['best_exploration']:.3f}",
                                found=f"{stat['best_found_fraction']:.2f}")
                bar.update(1)
        if bar is not None:
            bar.close()
        px, pf = alg.pareto()
        order = np.argsort(pf[:, 0])
        px, pf = px[order], pf[order]
        vtasks = [
            TaskSpec(world_seed(cfg.seed, VALIDATION_STREAM, k), cfg.family, cfg.inputs,
                     cfg.hidden, cfg.validation_episode, world_seed(cfg.seed, 99, k),
                     stop_when_done=True, pool="validation", output_mapping=cfg.output_mapping)
            for k in range(cfg.validation)
        ]
        vres = _evaluate(executor, vtasks, px)
    finally:
        if own is not None:
            if hasattr(own, "shutdown"):
                own.shutdown()
            if hasattr(own, "close"):
                own.close()
    score = mission_score(vres)
    pick = select_member(score, pf)
    wall = time.perf_counter() - t0
    v_ff = np.mean([r["found_fraction"] for r in vres], axis=0)
    v_rep = np.sum([r["reports"] for r in vres], axis=0)
    v_true = np.sum([r["true_reports"] for r in vres], axis=0)
    policy = Policy(
        arch=arch,
        spec=spec,
        output_mapping=cfg.output_mapping,
        weights=px[pick],
        objectives={"homing": float(-pf[pick, 0]), "exploration": float(-pf[pick, 1])},
        selection={
            "rule": "best validation score = mean found fraction - 0.5*mean(t_all/T) on "
                    f"{cfg.validation} held-out worlds (stream {VALIDATION_STREAM}); ties: "
                    "nearest the knee",
            "front_index": pick,
            "front_size": int(px.shape[0]),
            "validation_score": float(score[pick]),
            "validation_found_fraction": float(v_ff[pick]),
            "validation_precision": float(v_true[pick] / max(v_rep[pick], 1.0)),
        },
        training={**asdict(cfg), "evaluations": int(alg.n_evals), **imitation,
                  "generations_done": int(alg.info.get("generations", 0))},
        project_version=project_version(),
    )
    save_policy(policy, out / "policy.json")
    np.savez(out / "front_weights.npz", weights=px, objectives=-pf, score=score)
    _write_front_csv(out / "front.csv", pf, score, v_ff, v_rep, v_true, pick)
    _write_fitness(out, ck.stats)
    _plot_front(out / "pareto.png", alg.values, pf, pick, cfg)
    summary = {"wall_s": wall, "evaluations_this_run": n_evals, "pick": pick,
               "validation_score": float(score[pick]), "front_size": int(px.shape[0]),
               "out": str(out)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _write_front_csv(path: Path, pf: np.ndarray, score: np.ndarray, ff: np.ndarray,
                     rep: np.ndarray, tru: np.ndarray, pick: int) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["index", "homing", "exploration", "validation_score",
                    "validation_found_fraction", "validation_reports", "validation_true_reports",
                    "deployed"])
        for i in range(pf.shape[0]):
            w.writerow([i, f"{-pf[i, 0]:.6f}", f"{-pf[i, 1]:.6f}", f"{score[i]:.6f}",
                        f"{ff[i]:.4f}", int(rep[i]), int(tru[i]), int(i == pick)])


def _write_fitness(out: Path, stats: list[dict[str, float]]) -> None:
    if not stats:
        return
    keys = list(stats[0])
    with (out / "fitness.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(stats)
    cols = ["generation", "best_homing", "mean_homing", "best_exploration", "mean_exploration",
            "best_found_fraction", "front_size"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for s in stats:
        lines.append("| " + " | ".join(
            f"{s[c]:.3f}" if isinstance(s[c], float) else str(s[c]) for c in cols) + " |")
    (out / "fitness.md").write_text("\n".join(lines) + "\n")


def _plot_front(path: Path, pop_f: np.ndarray, pf: np.ndarray, pick: int,
                cfg: TrainConfig) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.scatter(-pop_f[:, 1], -pop_f[:, 0], s=12, c="lightgrey", label="final population")
    ax.plot(-pf[:, 1], -pf[:, 0], "o-", ms=4, label="Pareto-optimal front")
    ax.plot(-pf[pick, 1], -pf[pick, 0], "r*", ms=14, label="deployed member")
    ax.set_xlabel("exploration f2 (fraction of reachable cells marked)")
    ax.set_ylabel("homing f1 (mean 1/(C+1))")
    ax.set_title(f"ENN ({cfg.inputs}) after {cfg.generations} generations, seed {cfg.seed}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _parser() -> argparse.ArgumentParser:
    d = TrainConfig()
    p = argparse.ArgumentParser(prog="msl-train", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("enn_training"), help="output directory")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--inputs", default=d.inputs, choices=sorted(INPUT_SPECS))
    p.add_argument("--hidden", type=int, default=d.hidden)
    p.add_argument("--population", type=int, default=None, help=f"default {d.population}")
    p.add_argument("--generations", type=int, default=None, help=f"default {d.generations}")
    p.add_argument("--worlds", type=int, default=None, help=f"default {d.worlds}")
    p.add_argument("--episode", type=float, default=None, help=f"s, default {d.episode:g}")
    p.add_argument("--validation", type=int, default=None, help=f"default {d.validation}")
    p.add_argument("--variation", default=d.variation, choices=("sbx", "hybrid"))
    p.add_argument("--family", default=None, help="train on one world family only")
    p.add_argument("--output-mapping", default=d.output_mapping, choices=sorted(OUTPUT_MAPPINGS),
                   help=f"network outputs -> (v, omega) (default {d.output_mapping})")
    p.add_argument("--imitation-worlds", type=int, default=None,
                   help="seed part of the initial population by imitation of the frontier "
                        f"teacher fitted on this many training worlds (0: off; default "
                        f"{d.imitation_worlds})")
    p.add_argument("--quick", action="store_true",
                   help="tiny configuration for tests (well under 60 s)")
    p.add_argument("--workers", type=int, default=2, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:port)")
    p.add_argument("--no-resume", action="store_true", help="ignore an existing checkpoint")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--install", action="store_true",
                   help="copy the resulting policy.json over the shipped default policy "
                        "(msl_agents/policies/enn_default.json in the source tree)")
    return p


def config_from_args(a: argparse.Namespace) -> TrainConfig:
    """The :class:`TrainConfig` an argument namespace asks for."""
    base = QUICK if a.quick else TrainConfig()
    over = {k: getattr(a, k) for k in ("population", "generations", "worlds", "episode",
                                       "validation", "imitation_worlds")
            if getattr(a, k) is not None}
    if a.inputs != "frontier" and a.imitation_worlds is None:
        over["imitation_worlds"] = 0  # the teacher is written in the frontier spec's inputs
    return replace(base, seed=a.seed, inputs=a.inputs, hidden=a.hidden,
                   variation=a.variation, family=a.family, output_mapping=a.output_mapping,
                   **over)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``msl-train``."""
    a = _parser().parse_args(argv)
    cfg = config_from_args(a)
    try:
        cfg.validate()
    except ValueError as exc:
        print(f"msl-train: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT
    summary = train(cfg, a.out, workers=a.workers, scheduler=a.scheduler,
                    resume=not a.no_resume, progress=not a.no_progress)
    print(f"msl-train: {summary['front_size']} members on the front, deployed member "
          f"{summary['pick']} (validation score {summary['validation_score']:.3f}), "
          f"{summary['wall_s']:.0f} s -> {a.out / 'policy.json'}")
    if a.install:
        dst = source_policy_path()
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(a.out / "policy.json", dst)
        print(f"msl-train: installed as {dst}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
