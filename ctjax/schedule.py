"""A run's timeline: the steps at which its members are evaluated, and the warm-up and
learning segments between them, each of which the host loop runs as one compiled program."""

from __future__ import annotations

from ctjax.settings import ProgramConfig


def evaluation_steps(cfg: ProgramConfig) -> list[int]:
    """The steps after which the members are evaluated: every multiple of ``eval.every``
    counted from step 0 that lies after the warm-up, and the run's final window of
    ``eval.final_window`` evaluations ``eval.final_every`` apart, ending at ``steps``."""
    every = range(cfg.eval.every * (cfg.train.warmup // cfg.eval.every + 1), cfg.steps + 1,
                  cfg.eval.every)
    final = (cfg.steps - i * cfg.eval.final_every for i in range(cfg.eval.final_window))
    return sorted({*every, *(step for step in final if step > cfg.train.warmup)})


def schedule(cfg: ProgramConfig) -> list[tuple[str, int, int]]:
    """``(phase, env steps, step at its end)``: the warm-up, then learning segments that end at
    the evaluation steps (:func:`evaluation_steps`)."""
    done = cfg.train.warmup
    segments = [("warmup", done, done)] if done else []
    for end in evaluation_steps(cfg):
        segments.append(("learn", end - done, end))
        done = end
    return segments
