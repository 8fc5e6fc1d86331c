"""MuJoCo Warp against MJX's JAX physics: ms per learning step per task, one panel per member
count, from the ``ab-*.json`` files of a results directory (``bench.py throughput``) of one
card; with a ``stages-*.json`` (``bench.py stages``), a last panel splits that program's step
into physics, agent updates, c.t. and the rest, beside its evaluation. Writes ``ab.png``.

    python experiments/plot_ab.py experiments/results/warp-physics [--members 20,90] [--card H100]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

TASKS = ("hopper", "walker", "ant", "cheetah",
         "gym/hopper", "gym/walker", "gym/ant", "gym/cheetah")
IMPL_COLORS = {"warp": "#2a9d8f", "jax": "#8d99ae"}


def load(results: Path, pattern: str, card: str) -> tuple[list[dict], set[str]]:
    """The rows of the files matching ``pattern`` whose card contains ``card``, and those
    files' provenance lines."""
    rows, provenance = [], set()
    for path in sorted(results.glob(pattern)):
        data = json.loads(path.read_text())
        if card.lower() not in data["card"].lower():
            continue
        provenance.add(f'{data["card"]}, commit {data["commit"]}, {data["date"][:10]}')
        rows += [{**row, "xla_flags": data.get("xla_flags", "")} for row in data["rows"]]
    return rows, provenance


def step_split(rows: list[dict]) -> dict[str, float]:
    """ms per step of each part of a learning step, from the stages rows: each part is what
    removing it saves; the rest is what no removal accounts for."""
    ms = {row["without"]: row["learn_ms_per_step"] for row in rows}
    whole = ms["nothing"]
    parts = {"physics": "env_step", "agent updates": "agent_updates",
             "c.t.": "mixing_discriminator_beta"}
    split = {name: max(0.0, whole - ms[key]) for name, key in parts.items() if key in ms}
    split["the rest"] = max(0.0, whole - sum(split.values()))
    return split


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--card", default="", help="only the files of the card whose name "
                        "contains this (default: every file)")
    parser.add_argument("--members", default="20,90", help="the member counts, a panel each")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker

    rows, provenance = load(args.results, "ab-*.json", args.card)
    stages, stage_provenance = load(args.results, "stages-*.json", args.card)
    if not rows:
        raise SystemExit(f"plot_ab: no ab-*.json rows of card {args.card!r} in {args.results}")
    members = [int(m) for m in args.members.split(",")]
    top = 1.6 * max(row["learn_ms_per_step"] for row in rows)
    panels = len(members) + bool(stages)
    figure, axes = plt.subplots(1, panels, figsize=(3.6 * panels, 3.2), squeeze=False)
    for ax, count in zip(axes[0], members):
        ms = {(row["env"], row["impl"]): row["learn_ms_per_step"] for row in rows
              if row["members"] == count and not row["xla_flags"]}
        for offset, impl in ((-0.2, "warp"), (0.2, "jax")):
            xs = [i + offset for i, task in enumerate(TASKS) if (task, impl) in ms]
            ax.bar(xs, [ms[TASKS[round(x - offset)], impl] for x in xs], width=0.4,
                   color=IMPL_COLORS[impl], label=impl)
        for i, task in enumerate(TASKS):
            if (task, "warp") in ms and (task, "jax") in ms:
                ax.text(i, max(ms[task, "warp"], ms[task, "jax"]) * 1.08,
                        f'{ms[task, "jax"] / ms[task, "warp"]:.2g}x', ha="center", fontsize=6)
        ax.set_yscale("log")
        ax.set_ylim(1, top)  # one scale for every member count
        ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.yaxis.set_minor_formatter(ticker.NullFormatter())
        ax.set_xticks(range(len(TASKS)), TASKS, rotation=45, ha="right", fontsize=7)
        ax.set_title(f"{count} members of SAC+c.t.", fontsize=8)
        ax.set_ylabel("ms per learning step", fontsize=8)
        ax.grid(True, axis="y", which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7, title="physics", title_fontsize=7)
    if stages:
        ax, row = axes[0][-1], next(r for r in stages if r["without"] == "nothing")
        bottom = 0.0
        for name, value in step_split(stages).items():
            if value > 0:
                ax.bar([0], [value], bottom=bottom, width=0.5, label=f"{name}: {value:.2f} ms")
                bottom += value
        ax.set_xlim(-0.6, 1.6)
        ax.set_xticks([])
        ax.set_ylabel("ms a step saved without it", fontsize=8)
        ax.set_title(f'{row["env"]}, {row["members"]} members, {row["impl"]}: '
                     f'{row["learn_ms_per_step"]:.2f} ms a step;\nan evaluation of a fresh '
                     f'policy {row["eval_s"]:.1f} s', fontsize=8)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(0.42, 0.5))
        provenance |= stage_provenance
    figure.suptitle("; ".join(sorted(provenance)), fontsize=7)
    figure.tight_layout()
    out = args.out or args.results / "ab.png"
    figure.savefig(out, dpi=150, metadata={"Software": None})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
