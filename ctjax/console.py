"""Progress on the terminal, for the command line and for ``ctjax.run``: a line per stage of a
run, and a bar of member-steps through the learning phase with each variant's evaluation
return (:class:`Console`, a progress callback of :func:`ctjax.runner.run`)."""

from __future__ import annotations

from pathlib import Path

from tqdm import tqdm

from ctjax import config as configuration
from ctjax.config import Config
from ctjax.logs import variant_means
from ctjax.overrides import as_override


def run(config: Config, progress=None, **kwargs) -> Path:
    """``ctjax.run``: :func:`ctjax.runner.run` with a :class:`Console` as the progress unless
    another ``progress(step, info)`` is given (``lambda step, info: None`` is silent)."""
    from ctjax import runner  # JAX: on first use

    return runner.run(config, progress or Console(config), **kwargs)


# tqdm's own rate and ETA would count the wall time of the first chunk, which includes the
# wait for the evaluation program's compile; the bar shows the runner's learning seconds.
BAR_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]"


class Console:
    """Progress on the terminal: a line per stage, and for the learning phase a bar of
    member-steps whose rate and ETA count learning only (not the warm-up or compiling)."""

    def __init__(self, config: Config, enabled: bool = True):
        self.config, self.enabled, self.bar, self.members = config, enabled, None, 1
        self.learned, self.learning_s = 0, 0.0

    def __call__(self, step: int, info: dict) -> None:
        event = info["event"]
        if not self.enabled:
            return
        if event == "start":
            self.members = info["members"]
            program = self.config.program
            variants = len(program.variants)
            print(f"ctjax: {program.env}, {_count(info['members'], 'member')} ("
                  f"{_count(variants, 'variant')} x {_count(program.seeds, 'seed')}), "
                  f"{program.steps} steps each")
            changed = configuration.changed(self.config)
            changed.pop("out", None)
            if variants > 1:  # the variants name their algos
                changed.pop("algo", None)
            elif changed.get("variants") == [program.algo]:
                changed.pop("variants")
            if changed:
                print("ctjax: settings other than the defaults: " + " ".join(
                    as_override(k, v) for k, v in changed.items()))
            if info["compiling"]:
                names = ", ".join(_program_name(key) for key in info["compiling"])
                print(f"ctjax: compiling {names}; each phase starts once its program is ready")
            print(f"ctjax: writing to {info['out']} (every setting: config.json there)",
                  flush=True)
        elif event == "learning":
            total = self.members * self.config.program.steps
            self.bar = tqdm(total=total, initial=self.members * step, unit="member-step",
                            unit_scale=True, dynamic_ncols=True, bar_format=BAR_FORMAT)
        elif event == "compiled":
            write = self.bar.write if self.bar else print
            write(f"ctjax: compiled in {info['compile_s']:.1f} s, of which the run waited "
                  f"{info['compile_wait_s']:.1f} s")
        elif event == "segment" and info["phase"] == "warmup":
            print(f"ctjax: warm-up of {info['length']} random steps done", flush=True)
        elif event == "segment" and self.bar is not None:
            self.learned += self.members * info["length"]
            self.learning_s += info["seconds"]
            left = self.bar.total - self.bar.n - self.members * info["length"]
            shown = [learning_pace(self.learned, self.learning_s, left)]
            if info["eval_rows"]:
                shown.append(eval_returns(info["eval_rows"]))
            self.bar.set_postfix_str(", ".join(shown), refresh=False)
            self.bar.update(self.members * info["length"])
        elif event == "end":
            if self.bar is not None:
                self.bar.close()
            out = self.config.run.out
            summary = info["summary"]
            if info["stopped"]:
                print(f"ctjax: stopped at step {step} ({info['stopped']}); continue with: "
                      f"python -m ctjax.train resume={Path(out).absolute()}")
            elif summary is not None:
                timing, overflow = summary["timing"], summary["overflow"]
                print(f"ctjax: {summary['members']} members x {summary['steps']} steps, "
                      f"{summary['physics']['impl']} physics, compile {timing['compile_s']:.1f} s "
                      f"(waited {timing['compile_wait_s']:.1f} s), "
                      f"{timing['member_steps_per_s']:.0f} member-steps/s, physics overflows "
                      f"{overflow['train_steps']} (evaluation {overflow['eval_steps']}); "
                      f"wrote {out}")


def learning_pace(member_steps: int, seconds: float, left: int) -> str:
    """``ETA 1:30, 3.20k member-steps/s``: the time ``left`` member-steps take at the rate of
    ``member_steps`` learned in ``seconds``."""
    rate = member_steps / max(seconds, 1e-9)
    return (f"ETA {tqdm.format_interval(left / rate)}, "
            f"{tqdm.format_sizeof(rate)} member-steps/s")


def eval_returns(rows: list[dict]) -> str:
    """``eval return sac=812 sac_ct=1034``: each variant's mean over its seeds."""
    return "eval return " + " ".join(f"{variant}={mean:.0f}"
                                     for variant, mean in variant_means(rows).items())


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}{'s' * (number != 1)}"


def _program_name(key: tuple) -> str:
    phase, length = key
    return phase if length is None else f"{phase} ({length} steps)"
