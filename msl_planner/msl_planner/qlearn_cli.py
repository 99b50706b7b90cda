"""``msl-qlearn``: the §6.3 multi-agent Q-learning experiment (Figs. 6.1–6.4).

One, four and five agents share one Q-table in the 30 × 20 door world of
:mod:`msl_planner.qworld` (walls, absorbing cells, a door that toggles between
episodes, a goal). For every number of agents and seed the command learns
until the greedy policy is optimal from the start in both door states (within
``--conv-tol``, for ``--patience`` episodes in a row) and records the episodes,
agent-steps and learning CPU time to convergence. It then compares the learned
greedy policy with value iteration's on the same world.

Outputs in ``--out`` (default ``msl_runs/qlearn-<time>``):

* ``runs.csv``: one row per (agents, seed);
* ``curves.csv``: per episode of every run (CPU time, return, greedy J);
* ``summary.json``: the settings, value-iteration optimum and per-agent-count means;
* ``fig_6_1_world.png``: the world with value iteration's policy (both door states);
* ``fig_6_2_agents_1.png``, ``fig_6_3_agents_4.png``, ``fig_6_4_agents_5.png``
  (``learning_agents_<n>.png`` for other counts): return per episode against
  learning CPU time;
* ``convergence.png``: episodes and CPU time to convergence against agents.

Usage: ``msl-qlearn [--quick] [--agents 1 4 5] [--seeds 5] [--out DIR]``.
``--quick`` (one seed, at most 1500 episodes per run) takes well under 30 s.

Defaults: deterministic moves (``--p-intended 1``; the thesis does not say
that §6.3's moves slip), α = 1 (the natural rate for deterministic
transitions; 0.2 by default with slips), ε = 0.1, γ = 1, agents start at S,
converged = greedy return within 0.5 of the optimum in both door states for
10 episodes in a row.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from msl_planner.errors import EXIT_INVALID_INPUT, ConfigError
from msl_planner.qlearning import (
    QLearningConfig,
    QRun,
    greedy_policy,
    greedy_return,
    policy_agreement,
    run_qlearning,
)
from msl_planner.qworld import WORLD_6_1, DoorWorld, door_world
from msl_planner.value_iteration import ViResult, greedy_path, value_iteration

FIG_NAMES = {1: "fig_6_2_agents_1.png", 4: "fig_6_3_agents_4.png", 5: "fig_6_4_agents_5.png"}


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="msl-qlearn", description="Multi-agent Q-learning experiment of thesis §6.3."
    )
    ap.add_argument("--quick", action="store_true",
                    help="one seed, at most 1500 episodes, patience 5 (< 30 s)")
    ap.add_argument("--agents", type=int, nargs="+", default=[1, 4, 5])
    ap.add_argument("--seeds", type=int, default=5, help="runs per number of agents")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=6000, help="episode limit per run")
    ap.add_argument("--alpha", type=float, default=None,
                    help="learning rate α (default 1.0 with deterministic moves, else 0.2)")
    ap.add_argument("--epsilon", type=float, default=0.1, help="ε of the ε-greedy behaviour")
    ap.add_argument("--gamma", type=float, default=1.0, help="discount γ")
    ap.add_argument("--p-intended", type=float, default=1.0,
                    help="probability that a move goes where intended (1: deterministic)")
    ap.add_argument("--conv-tol", type=float, default=0.5,
                    help="converged when the greedy return is within this of the optimum")
    ap.add_argument("--patience", type=int, default=10,
                    help="episodes in a row the criterion must hold")
    ap.add_argument("--start", choices=["fixed", "random"], default="fixed",
                    help="agents start at S (fixed) or at random states every episode")
    ap.add_argument("--max-steps", type=int, default=400, help="ticks per episode")
    ap.add_argument("--out", default="", help="output directory")
    ap.add_argument("--no-plots", action="store_true")
    return ap


def _optimum(dw: DoorWorld) -> list[ViResult]:
    return [value_iteration(m, start=s) for m, s in zip(dw.mdps, dw.starts, strict=True)]


def _run_row(dw: DoorWorld, opt: list[ViResult], run: QRun, seed: int,
             cfg: QLearningConfig, wall_s: float) -> dict:
    row: dict = {
        "agents": run.n_agents,
        "seed": seed,
        "converged": int(run.converged),
        "episodes_to_converge": run.converged_episode if run.converged else "",
        "cpu_to_converge_s": round(run.cpu_to_converge_s, 4) if run.converged else "",
        "episodes_run": run.episodes,
        "agent_steps": run.total_steps,
        "cpu_total_s": round(run.curve["cpu_s"][-1], 4),
        "wall_s": round(wall_s, 3),
    }
    for k, (mdp, o, s) in enumerate(zip(dw.mdps, opt, dw.starts, strict=True)):
        j, _ = greedy_return(mdp, greedy_policy(run.q[k]), s, cfg.horizon)
        row[f"J_learned_{k}"] = round(j, 4)
        row[f"J_opt_{k}"] = round(float(o.values[s]), 4)
        row[f"policy_agreement_{k}"] = round(policy_agreement(mdp, run.q[k], o), 4)
        learned_path = greedy_path(mdp, greedy_policy(run.q[k]), s)
        row[f"path_len_learned_{k}"] = len(learned_path) - 1
        row[f"path_len_opt_{k}"] = len(greedy_path(mdp, o.policy, s)) - 1
    return row


def _write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(rows[0].keys())
    for r in rows[1:]:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def _summary(rows: list[dict]) -> dict:
    out: dict = {}
    for n in sorted({r["agents"] for r in rows}):
        rs = [r for r in rows if r["agents"] == n]
        conv = [r for r in rs if r["converged"]]
        eps = np.array([r["episodes_to_converge"] for r in conv], dtype=float)
        cpu = np.array([r["cpu_to_converge_s"] for r in conv], dtype=float)
        out[str(n)] = {
            "runs": len(rs),
            "converged": len(conv),
            "episodes_mean": float(eps.mean()) if eps.size else None,
            "episodes_std": float(eps.std()) if eps.size else None,
            "cpu_s_mean": float(cpu.mean()) if cpu.size else None,
            "cpu_s_std": float(cpu.std()) if cpu.size else None,
            "agent_steps_mean": float(np.mean([r["agent_steps"] for r in conv])) if conv
            else None,
            "policy_agreement_mean": [
                float(np.mean([r[f"policy_agreement_{k}"] for r in rs])) for k in (0, 1)
            ],
        }
    return out


def _plot(out: Path, dw: DoorWorld, opt: list[ViResult], runs: list[tuple[int, QRun]],
          rows: list[dict]) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    # Fig. 6.1: the world and value iteration's policy in both door states
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    masks = dw.masks
    rows_, cols_ = masks["occupied"].shape
    for ax, mdp, o, name, start in zip(axes, dw.mdps, opt, dw.names, dw.starts, strict=True):
        img = np.ones((rows_, cols_, 3)) * 0.15
        img[~masks["occupied"]] = (0.92, 0.92, 0.92)
        img[masks["occupied"]] = (1.0, 1.0, 1.0)
        img[masks["penalty"]] = (0.85, 0.15, 0.15)
        img[masks["goal"]] = (0.15, 0.7, 0.2)
        closed = name.endswith("closed")
        img[masks["door"]] = (0.1, 0.2, 0.8) if closed else (0.55, 0.65, 1.0)
        ax.imshow(img, origin="lower", interpolation="nearest")
        ax.set_facecolor((0.15, 0.15, 0.15))
        live = o.policy >= 0
        cells = mdp.cells[live]
        mv = mdp.moves[o.policy[live]]
        ax.quiver(cells[:, 1], cells[:, 0], mv[:, 0], mv[:, 1], angles="xy", scale_units="xy",
                  scale=2.2, width=0.003, color="0.3")
        path = greedy_path(mdp, o.policy, start)
        pc = mdp.cells[path]
        ax.plot(pc[:, 1], pc[:, 0], "-", color="orange", lw=2)
        sr, sc = np.argwhere(masks["start"])[0]
        ax.plot(sc, sr, "o", color="orange", ms=8)
        ax.set_title(f"{name}: value iteration policy, J* = {o.values[start]:.1f}")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("Fig. 6.1 world: walls (white), absorbing (red), door (blue), goal (green)")
    fig.tight_layout()
    p = out / "fig_6_1_world.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files.append(p.name)

    # Figs. 6.2-6.4: return per episode against learning CPU time
    for n in sorted({r.n_agents for _, r in runs}):
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for seed, r in ((s, r) for s, r in runs if r.n_agents == n):
            cpu = np.asarray(r.curve["cpu_s"])
            ret = np.asarray(r.curve["mean_return"])
            k = min(25, len(ret))
            smooth = np.convolve(ret, np.ones(k) / k, mode="valid")
            (line,) = ax.plot(cpu[k - 1:], smooth, lw=1.2, label=f"seed {seed}")
            if r.converged:
                ax.axvline(r.cpu_to_converge_s, color=line.get_color(), ls=":", lw=1)
        for o, s, name, ls in zip(opt, dw.starts, dw.names, ("--", "-."), strict=True):
            ax.axhline(o.values[s], color="k", ls=ls, lw=0.8, label=f"J* {name}")
        ax.set_xlabel("learning CPU time (s)")
        ax.set_ylabel("mean return per episode (moving average of 25)")
        ax.set_title(f"Q-learning, {n} agent{'s' if n > 1 else ''} sharing one Q-table "
                     "(dotted: convergence)")
        ax.legend(fontsize=7, loc="lower right")
        fig.tight_layout()
        p = out / FIG_NAMES.get(n, f"learning_agents_{n}.png")
        fig.savefig(p, dpi=110)
        plt.close(fig)
        files.append(p.name)

    # convergence against the number of agents
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    ns = sorted({r["agents"] for r in rows})
    for ax, key, label in zip(axes, ("episodes_to_converge", "cpu_to_converge_s"),
                              ("episodes to convergence", "learning CPU s to convergence"),
                              strict=True):
        for n in ns:
            vals = [float(r[key]) for r in rows if r["agents"] == n and r["converged"]]
            ax.plot([n] * len(vals), vals, "o", color="tab:blue", alpha=0.5)
            if vals:
                ax.errorbar(n, np.mean(vals), yerr=np.std(vals), fmt="s", color="k", capsize=4)
        ax.set_xticks(ns)
        ax.set_xlabel("agents sharing the Q-table")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.suptitle("Convergence against the number of agents (mean ± std, dots: seeds)")
    fig.tight_layout()
    p = out / "convergence.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files.append(p.name)
    return files


def run(args: argparse.Namespace) -> int:
    """Run the experiment described by parsed ``args``; returns the exit code."""
    if args.quick:
        args.seeds = 1
        args.episodes = min(args.episodes, 1500)
        args.patience = min(args.patience, 5)
    if args.alpha is None:
        args.alpha = 1.0 if args.p_intended >= 1.0 else 0.2
    if args.seeds < 1 or any(n < 1 for n in args.agents):
        raise ConfigError("agents/seeds", "need at least one seed and one agent")
    cfg = QLearningConfig(alpha=args.alpha, gamma=args.gamma, epsilon=args.epsilon,
                          max_steps=args.max_steps, max_episodes=args.episodes,
                          start=args.start, conv_tol=args.conv_tol, patience=args.patience)
    cfg.validate()
    dw = door_world(WORLD_6_1, p_intended=args.p_intended, gamma=args.gamma)
    opt = _optimum(dw)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("msl_runs") / f"qlearn-{stamp}"
    out.mkdir(parents=True, exist_ok=True)
    print(f"world 30x20, p_intended={args.p_intended}, gamma={args.gamma}; value iteration: "
          + "; ".join(f"{n}: J*={o.values[s]:.2f} ({o.sweeps} sweeps, {o.total_time_s*1e3:.1f} ms)"
                      for n, o, s in zip(dw.names, opt, dw.starts, strict=True)))
    rows: list[dict] = []
    curves: list[dict] = []
    runs: list[tuple[int, QRun]] = []
    t_all = time.perf_counter()
    for n in args.agents:
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            rng = np.random.default_rng([seed, n])
            t0 = time.perf_counter()
            r = run_qlearning(dw.mdps, dw.starts, opt, n, cfg, rng)
            row = _run_row(dw, opt, r, seed, cfg, time.perf_counter() - t0)
            rows.append(row)
            runs.append((seed, r))
            for i in range(len(r.curve["episode"])):
                curves.append({"agents": n, "seed": seed,
                               **{k: v[i] for k, v in r.curve.items()}})
            status = (f"converged at episode {r.converged_episode} "
                      f"({r.cpu_to_converge_s:.2f} s CPU)" if r.converged
                      else f"not converged in {r.episodes} episodes")
            print(f"agents {n} seed {seed}: {status}; {r.total_steps} agent-steps; greedy J "
                  f"{row['J_learned_0']:.2f}/{row['J_learned_1']:.2f} vs VI "
                  f"{row['J_opt_0']:.2f}/{row['J_opt_1']:.2f}; policy agreement "
                  f"{row['policy_agreement_0']:.2f}/{row['policy_agreement_1']:.2f}", flush=True)
    _write_csv(out / "runs.csv", rows)
    _write_csv(out / "curves.csv", curves)
    summary = _summary(rows)
    files = [] if args.no_plots else _plot(out, dw, opt, runs, rows)
    with (out / "summary.json").open("w") as fh:
        json.dump({
            "settings": {k: v for k, v in vars(args).items()},
            "qlearning": cfg.__dict__,
            "value_iteration": {
                name: {"J_start": float(o.values[s]), "sweeps": o.sweeps,
                       "time_s": o.total_time_s}
                for name, o, s in zip(dw.names, opt, dw.starts, strict=True)},
            "by_agents": summary,
            "figures": files,
        }, fh, indent=2)
    print("\nagents  converged  episodes (mean ± std)  CPU s (mean ± std)  agent-steps  "
          "policy agreement open/closed")
    for n, s in summary.items():
        eps = "-" if s["episodes_mean"] is None else \
            f"{s['episodes_mean']:8.0f} ± {s['episodes_std']:<6.0f}"
        cpu = "-" if s["cpu_s_mean"] is None else f"{s['cpu_s_mean']:7.2f} ± {s['cpu_s_std']:<5.2f}"
        steps = "-" if s["agent_steps_mean"] is None else f"{s['agent_steps_mean']:10.0f}"
        agree = "/".join(f"{a:.2f}" for a in s["policy_agreement_mean"])
        print(f"{n:>6}  {s['converged']:>4}/{s['runs']:<4}  {eps:>21}  {cpu:>18}  {steps:>11}  "
              f"{agree}")
    print(f"\noutputs in {out} ({time.perf_counter() - t_all:.1f} s)")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point ``msl-qlearn``."""
    args = _parser().parse_args(argv)
    try:
        return run(args)
    except ConfigError as exc:
        print(f"msl-qlearn: {exc}", file=sys.stderr)
        return EXIT_INVALID_INPUT


if __name__ == "__main__":
    sys.exit(main())
