"""The figure of a results directory whose claim is a few numbers, drawn from its raw files:

- ``cold-start``: per run, the compile's wall time and the part of it the run waited for;
- ``checkpoint``: a checkpoint's bytes by part of the state, and on disk;
- ``solver``: ms per step of 256 envs and the random-policy reward per env and solver setting;
- ``gym-fidelity``: per Gymnasium task, the one-step errors against Gymnasium on CPU, and
  on the GPU the ms per step and one-step errors per solver setting.

    python experiments/plot_results.py experiments/results/cold-start [--out FILE]

Writes ``<directory name>.png`` into the directory.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def cold_start(directory: Path, plt):
    runs = {path.name.removesuffix("-summary.json"): json.loads(path.read_text())["timing"]
            for path in sorted(directory.glob("*-summary.json"))}
    fig, ax = plt.subplots(figsize=(6, 3.2))
    names = list(runs)
    ax.barh(names, [runs[n]["compile_s"] for n in names], color="lightgray",
            label="compile (first lowering to last program compiled)")
    ax.barh(names, [runs[n]["compile_wait_s"] for n in names], color="tab:blue",
            label="of which the run waited")
    ax.axvline(30, color="black", linestyle=":", label="goal: a wait of at most 30 s")
    ax.set_xlabel("seconds, cold process")
    ax.legend(fontsize=7, loc="lower right")
    return fig


def checkpoint(directory: Path, plt):
    parts = ["buffer_bytes", "agent_bytes", "mixing_bytes", "env_bytes"]
    files = sorted(directory.glob("hopper-*.json"))
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for row, path in enumerate(files):
        # the JSON line checkpoint_cost.py printed (the H100 file also caught MJX's notices)
        data, left = json.loads(path.read_text().strip().splitlines()[-1]), 0.0
        for part, color in zip(parts, ["tab:blue", "tab:orange", "tab:green", "tab:red"]):
            ax.barh(row, data[part] / 1e6, left=left, color=color,
                    label=part.removesuffix("_bytes") if row == 0 else None)
            left += data[part] / 1e6
        ax.plot(data["on_disk_bytes"] / 1e6, row, "k|", markersize=30,
                label="on disk" if row == 0 else None)
        ax.text(left + 5, row, f"written in {data['write_seconds']} s", va="center", fontsize=8)
    ax.set_yticks(range(len(files)), [p.stem for p in files])
    ax.set_xlabel("MB (16 members, 200k-transition buffers)")
    ax.set_xlim(0, 560)
    ax.legend(fontsize=7, ncol=5, loc="lower center", bbox_to_anchor=(0.5, 1.0),
              markerscale=0.3)
    return fig


def solver(directory: Path, plt):
    rows = json.loads((directory / "random-actions.json").read_text())["rows"]
    envs, settings = sorted({r["env"] for r in rows}), ["1x4", "2x6", "xml"]
    by = {(r["env"], r["setting"]): r for r in rows}
    fig, (speed, reward) = plt.subplots(1, 2, figsize=(10, 3.4))
    width = 0.8 / len(settings)
    for i, setting in enumerate(settings):
        x = [e + i * width for e in range(len(envs))]
        speed.bar(x, [by[env, setting]["ms_per_step"] for env in envs], width, label=setting)
        reward.bar(x, [by[env, setting]["mean_reward"] / by[env, "xml"]["mean_reward"]
                       for env in envs], width, label=setting)
    for ax in (speed, reward):
        ax.set_xticks([e + width for e in range(len(envs))], envs)
    speed.legend(fontsize=7, title="iterations x line search", title_fontsize=7)
    speed.set_ylabel("ms per step of 256 envs")
    reward.set_ylabel("random-policy reward / model's own")
    reward.axhline(1.0, color="black", linewidth=0.8)
    return fig


def gym_fidelity(directory: Path, plt):
    rows = json.loads((directory / "one-step-cpu.json").read_text())["rows"]
    benches = [json.loads(p.read_text()) for p in sorted(directory.glob("solver-gym-*.json"))]
    fig, (cpu, speed, gpu) = plt.subplots(1, 3, figsize=(14, 3.4))
    tasks = [r["task"] for r in rows]
    for offset, key, label in [(-0.2, "obs_error_median", "median"),
                               (0.2, "obs_error_max", "max")]:
        cpu.bar([i + offset for i in range(len(rows))], [r[key] for r in rows], 0.4,
                label=f"{label} over states")
    cpu.set_xticks(range(len(rows)), tasks)
    cpu.set_title("one step on CPU, the model's solver", fontsize=9)
    cpu.set_ylabel("observation |ctjax - Gymnasium|")
    by = {(r["env"], r["setting"]): (r, bench["card"]) for bench in benches
          for r in bench["rows"]}
    for offset, setting in [(-0.2, "xml"), (0.2, "2x6")]:
        x = [i + offset for i, task in enumerate(tasks) if (task, setting) in by]
        measured = [by[task, setting][0] for task in tasks if (task, setting) in by]
        label = "model's own" if setting == "xml" else "(2, 6)"
        speed.bar(x, [r["ms_per_step"] for r in measured], 0.4, label=label)
        gpu.bar(x, [r["obs_error_max"] for r in measured], 0.4, label=f"{label}, max")
    cards = sorted({card for _, card in by.values()})
    for ax in (speed, gpu):
        ax.set_xticks(range(len(tasks)), tasks)
        ax.legend(fontsize=7)
    speed.set_title(f"256 envs on the GPU ({', '.join(cards)})", fontsize=9)
    speed.set_ylabel("ms per step")
    gpu.set_title("one step on the GPU, per solver setting", fontsize=9)
    for ax in (cpu, gpu):
        ax.set_yscale("log")
    cpu.legend(fontsize=7)
    return fig


PLOTS = {"cold-start": cold_start, "checkpoint": checkpoint, "solver": solver,
         "gym-fidelity": gym_fidelity}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    name = args.directory.resolve().name
    if name not in PLOTS:
        parser.error(f"{name!r} has no plot here; allowed: {', '.join(PLOTS)}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = PLOTS[name](args.directory, plt)
    fig.tight_layout()
    out = args.out or args.directory / f"{name}.png"
    fig.savefig(out, dpi=120, metadata={"Software": None})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
