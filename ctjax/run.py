"""The thin shell around the compiled program: config, run directory, logs, progress, summary.

A run directory holds (DESIGN §4):
- ``config.json``: the resolved config, every key as ``dotted.key: value``;
- ``members.csv``: member, seed, variant;
- ``eval.csv``: one row per (step, member): seed, variant, return mean and std over episodes;
- ``train.csv``: one row per (chunk, member): losses, alpha, beta, mean distance, counts;
- ``summary.json``: final returns per member and per variant, timing and the device.
"""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path

import jax
import numpy as np
from tqdm import tqdm

from ctjax import config as configuration
from ctjax.config import Config, ConfigError
from ctjax.members import expand, member_params
from ctjax.train import compile_members, make_trainer

EVAL_COLUMNS = ["step", "member", "seed", "variant", "return_mean", "return_std"]
TRAIN_COLUMNS = ["step", "member", "seed", "variant", "phase", "episodes", "train_return",
                 "nonfinite", "critic_loss", "actor_loss", "q_mean", "alpha", "alpha_loss",
                 "entropy", "beta", "distance", "disc_loss", "eps_mean"]


def schedule(cfg: Config) -> list[tuple[str, int]]:
    """``(phase, env steps)`` segments: the warm-up, then learning chunks of ``eval.every``."""
    segments = [("warmup", cfg.train.warmup)]
    done = cfg.train.warmup
    while done < cfg.steps:
        length = min(cfg.eval.every, cfg.steps - done)
        segments.append(("learn", length))
        done += length
    return segments


def check_out_dir(out: str) -> None:
    path = Path(out)
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise ConfigError(f"out={out!r} already exists and is not empty; allowed: a new or "
                          "empty directory")


class _Table:
    """An append-only CSV file, flushed after every chunk so a crash loses at most one."""

    def __init__(self, path: Path, columns: list[str]):
        self._file = path.open("w", newline="")
        self._writer = csv.DictWriter(self._file, columns, restval="", extrasaction="ignore")
        self._writer.writeheader()

    def write(self, rows: list[dict]) -> None:
        self._writer.writerows(rows)
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def _scalar(value) -> float | int:
    value = np.asarray(value).item()
    return round(value, 6) if isinstance(value, float) else value


def run(cfg: Config, progress: bool = True) -> dict:
    """Trains every member of ``cfg`` and writes the run directory; returns the summary."""
    flat = configuration.flatten(cfg)
    print("ctjax: resolved config\n" + "\n".join(f"  {k}={v}" for k, v in flat.items()))
    members = expand(cfg)
    params = member_params(members)
    trainer = make_trainer(cfg)

    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(flat, indent=2) + "\n")
    with (out / "members.csv").open("w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["member", "seed", "variant"])
        writer.writerows([m.index, m.seed, m.variant] for m in members)
    eval_log = _Table(out / "eval.csv", EVAL_COLUMNS)
    train_log = _Table(out / "train.csv", TRAIN_COLUMNS)
    identity = [{"member": m.index, "seed": m.seed, "variant": m.variant} for m in members]

    state = jax.jit(jax.vmap(trainer.init))(params)
    compiled, compile_seconds, run_seconds = {}, 0.0, 0.0
    final = {}
    bar = tqdm(total=len(members) * cfg.steps, unit="member-step", unit_scale=True,
               disable=not progress, dynamic_ncols=True)
    for phase, length in schedule(cfg):
        if (phase, length) not in compiled:
            started = time.perf_counter()
            fn = compile_members(getattr(trainer, phase), length)
            compiled[phase, length] = fn.lower(state, params).compile()
            compile_seconds += time.perf_counter() - started
        started = time.perf_counter()
        state, metrics = compiled[phase, length](state, params)
        metrics = jax.device_get(metrics)
        run_seconds += time.perf_counter() - started
        rows = []
        for i, who in enumerate(identity):
            row = {**who, "phase": phase}
            row.update({k: _scalar(v[i]) for k, v in metrics.items() if k != "eval_returns"})
            rows.append(row)
        train_log.write(rows)
        if "eval_returns" in metrics:
            returns = np.asarray(metrics["eval_returns"])
            step = int(metrics["step"][0])
            eval_rows = [{"step": step, **who, "return_mean": _scalar(returns[i].mean()),
                          "return_std": _scalar(returns[i].std())}
                         for i, who in enumerate(identity)]
            eval_log.write(eval_rows)
            final = {row["member"]: row for row in eval_rows}
            bar.set_postfix(eval_return=f"{returns.mean():.1f}")
        bar.update(len(members) * length)
    bar.close()
    eval_log.close()
    train_log.close()

    summary = _summary(cfg, members, final, metrics, compile_seconds, run_seconds)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"ctjax: {len(members)} members x {cfg.steps} steps, compile {compile_seconds:.1f} s, "
          f"{summary['timing']['member_steps_per_s']:.0f} member-steps/s; wrote {out}")
    return summary


def _summary(cfg, members, final, metrics, compile_seconds, run_seconds) -> dict:
    per_variant = {}
    for m in members:
        per_variant.setdefault(m.variant, []).append(final[m.index]["return_mean"])
    device = jax.devices()[0]
    memory = device.memory_stats() or {}
    return {
        "env": cfg.env, "steps": cfg.steps, "members": len(members),
        "final": [{**final[m.index], "nonfinite": int(metrics["nonfinite"][m.index])}
                  for m in members],
        "variants": {label: {"seeds": len(v), "return_mean": float(np.mean(v)),
                             "return_std": float(np.std(v))} for label, v in per_variant.items()},
        "timing": {"compile_s": round(compile_seconds, 2), "run_s": round(run_seconds, 2),
                   "member_steps_per_s": len(members) * cfg.steps / max(run_seconds, 1e-9),
                   "device": device.device_kind, "platform": device.platform,
                   "jax": jax.__version__, "peak_device_bytes": memory.get("peak_bytes_in_use")},
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        cfg = configuration.parse(argv)
        check_out_dir(cfg.out)
    except ConfigError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2
    run(cfg)
    return 0
