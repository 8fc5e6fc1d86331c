"""The policies of a finished run evaluated under other MJX solver settings.

A run trained with a cheap solver setting learns in that setting's physics; whether its
policies also hold up in the model's own setting is what decides if the cheap setting may be
a default. This restores the newest checkpoint of ``RUN_DIR`` and evaluates every member's
deterministic policy under each setting of ``--settings`` (``ITERxLS``, or ``xml`` for the
model's own), with the same evaluation keys for every setting (those of the run's last
evaluation), so that the rows are paired episode for episode. One JSON file: the provenance
(as ``bench.py``), then per setting and member the returns of ``--episodes`` episodes.

    python experiments/solver_returns.py runs/hopper-1x4 --settings 1x4,2x6,xml --out F.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import jax
import numpy as np

from bench import _built, provenance, solver_setting
from ctjax import checkpoint, devices
from ctjax.config import parse
from ctjax.settings import ProgramConfig
from ctjax.members import expand


def evaluate_under(run_dir: Path, cfg: ProgramConfig, seed: int, setting: tuple[int, int],
                   episodes: int) -> dict:
    """The returns ``[members, episodes]`` of the newest checkpoint of ``run_dir`` (whose
    config is ``cfg``) under ``setting``, with its step and members."""
    physics = dataclasses.replace(cfg.physics, iterations=setting[0], ls_iterations=setting[1])
    cfg = dataclasses.replace(cfg, physics=physics,
                              eval=dataclasses.replace(cfg.eval, episodes=episodes))
    members = expand(cfg, seed)
    built, _, _, like, _ = _built(cfg)
    state, meta = checkpoint.restore(run_dir, like, checkpoint.identity(cfg, len(members), like))
    out = jax.jit(jax.vmap(built.evaluate))(state.agent, state.eval_key)
    returns = np.asarray(devices.fetch(out["eval_returns"]))
    return {"step": meta["step"], "returns": returns.astype(np.float64).round(3).tolist(),
            "members": [{"member": m.index, "seed": m.seed, "variant": m.variant}
                        for m in members]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--settings", default="xml")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    resumed = parse([f"resume={args.run_dir}"])
    cfg, seed = resumed.program, resumed.run.seed
    rows = []
    for text in args.settings.split(","):
        setting = solver_setting(text, cfg.env)
        row = {"setting": text, "iterations": setting[0], "ls_iterations": setting[1],
               **evaluate_under(args.run_dir, cfg, seed, setting, args.episodes)}
        mean = float(np.mean(row["returns"]))
        print(f"{args.run_dir} under {text} {setting}: mean return {mean:.1f}", flush=True)
        rows.append(row)
        args.out.write_text(json.dumps({**provenance(), "run_dir": str(args.run_dir),
                                        "episodes": args.episodes, "rows": rows}) + "\n")


if __name__ == "__main__":
    main()
