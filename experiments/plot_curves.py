"""Evaluation curves of one run directory: return mean over seeds per variant, with a band of
one standard deviation across seeds. Writes ``curves.png`` into the run directory.

    python experiments/plot_curves.py RUN_DIR [--out FILE]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ctjax.logs import load_run


def curves(run_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``variant -> (steps, mean over seeds, std over seeds)`` of the run's evaluations."""
    out = {}
    for variant, by_step in load_run(run_dir).evals.items():
        steps = np.array(sorted(by_step))
        out[variant] = (steps, np.array([by_step[s].mean() for s in steps]),
                        np.array([by_step[s].std() for s in steps]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    try:
        import matplotlib
    except ImportError:
        raise SystemExit("plot_curves needs matplotlib: pip install -e '.[plot]'") from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for variant, (steps, mean, std) in sorted(curves(args.run_dir).items()):
        ax.plot(steps, mean, label=variant)
        ax.fill_between(steps, mean - std, mean + std, alpha=0.2)
    ax.set_xlabel("env steps")
    ax.set_ylabel("evaluation return")
    ax.set_title(args.run_dir.name)
    ax.legend()
    fig.tight_layout()
    out = args.out or args.run_dir / "curves.png"
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
