"""Member-steps/s against the member count, one line per env, algo, card and commit over the
``throughput-*.json`` files of a results directory (``bench.py throughput``; learning only, the
mean where several rows have one member count), the rows that timed a full-length evaluation
as squares (learning with a 10-episode, 1000-step evaluation every 5000 steps), and Brax's SAC
as a cross when ``brax-sac-*.json`` is there. Writes ``throughput.png`` into the directory.

    python experiments/plot_bench.py experiments/results/throughput [--out FILE]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(10, 4.4))
    curves, cards = {}, set()
    for path in sorted(args.results.glob("throughput-*.json")):
        data = json.loads(path.read_text())
        cards.add(f'{data["card"]}, commit {data["commit"]}, {data["date"][:10]}')
        for row in data["rows"]:
            key = (row["env"], row["algo"], data["card"].replace("NVIDIA ", ""), data["commit"])
            curves.setdefault(key, []).append(row)
    for (env, algo, card, commit), rows in sorted(curves.items()):
        rates = {}
        for row in rows:
            rates.setdefault(row["members"], []).append(row["member_steps_per_s_learning"])
        if len(rates) < 2:
            continue
        members = sorted(rates)
        label = f"{env} {algo}, {card}, {commit}"
        line, = axes.plot(members, [sum(rates[m]) / len(rates[m]) for m in members], "o-",
                          label=f"{label} (learning)")
        full = [r for r in rows if "member_steps_per_s_full_eval" in r]
        if full:
            axes.plot([r["members"] for r in full],
                      [r["member_steps_per_s_full_eval"] for r in full],
                      "s", color=line.get_color(), label=f"{label} (with full evaluations)")
    for path in sorted(args.results.glob("brax-sac-*.json")):
        data = json.loads(path.read_text())
        row, card = data["rows"][-1], data["card"].replace("NVIDIA ", "")
        axes.plot([1], [row["env_steps_per_s"]], "kx", markersize=9,
                  label=f'Brax SAC, {row["env"]}, num_envs=1, {card}')
    axes.set_xscale("log", base=2)
    axes.set_yscale("log")
    axes.set_xlabel("members in one program")
    axes.set_ylabel("member-steps/s")
    axes.set_title("\n".join(sorted(cards)), fontsize=8)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1))
    figure.tight_layout()
    out = args.out or args.results / "throughput.png"
    figure.savefig(out, dpi=130, metadata={"Software": None})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
