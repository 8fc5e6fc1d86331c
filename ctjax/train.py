"""The command line: ``python -m ctjax.train env=ant algo=sac_ct seeds=8`` (or ``ctjax-train``).

Every argument is ``key=value`` (``--help`` lists them). Bad input prints one line, exits 2 and
writes nothing. Ctrl-C or SIGTERM checkpoints at the end of the running segment, writes
``summary.json``, prints the command that resumes the run and exits 130 (SIGTERM: 143); a
second Ctrl-C stops at once. Nothing here is imported by the compiled-program code.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

from tqdm import tqdm

from ctjax import config as configuration
from ctjax.config import Config
from ctjax.errors import UserError
from ctjax.overrides import as_override
from ctjax.settings import SWEEPABLE

EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


def usage() -> str:
    rows = configuration.describe()
    width = max(len(key) for key, _, _ in rows) + 2
    lines = ["usage: python -m ctjax.train [key=value ...]", "",
             "Trains SAC or TD3, with or without continuous transitions, on an MJX task; every "
             "member", "(seeds x variants) in one compiled program. Integers may be written "
             "1e5 or 100_000.", "", f"{'key':<{width}}{'default':<12}meaning"]
    lines += [f"{key:<{width}}{default:<12}{text}" for key, default, text in rows]
    lines += ["", "sweep.KEY=[v1,v2,...]   one variant per value (Cartesian product of "
              "several), for KEY in", "                        " + ", ".join(
                  SWEEPABLE),
              "variants=[v1,v2,...]    the variants one by one, each algo[key=value,...], e.g. "
              "sac_ct[ct.pairs=random]",
              "protocol=authors        the authors' code's schedule (keys given beside it win):",
              "                        " + " ".join(configuration.PRESETS["authors"]), "",
              "Examples:", "  python -m ctjax.train env=hopper algo=sac_ct seeds=8 steps=2e5",
              "  python -m ctjax.train env=ant 'sweep.algo=[sac,sac_ct]' seeds=4",
              "  python -m ctjax.train resume=runs/hopper-sac_ct-20261222-101500"]
    return "\n".join(lines)


class Console:
    """Progress on the terminal: a line per stage, and for the learning phase a bar of
    member-steps whose rate and ETA count learning only (not the warm-up or compiling)."""

    def __init__(self, config: Config, enabled: bool = True):
        self.config, self.enabled, self.bar, self.members = config, enabled, None, 1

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
                            unit_scale=True, dynamic_ncols=True)
        elif event == "compiled":
            write = self.bar.write if self.bar else print
            write(f"ctjax: compiled in {info['compile_s']:.1f} s, of which the run waited "
                  f"{info['compile_wait_s']:.1f} s")
        elif event == "segment" and info["phase"] == "warmup":
            print(f"ctjax: warm-up of {info['length']} random steps done", flush=True)
        elif event == "segment" and self.bar is not None:
            if info["eval_return"] is not None:
                self.bar.set_postfix(eval_return=f"{info['eval_return']:.1f}", refresh=False)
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


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}{'s' * (number != 1)}"


def _program_name(key: tuple) -> str:
    phase, length = key
    return phase if length is None else f"{phase} ({length} steps)"


class Interrupts:
    """SIGINT and SIGTERM ask the run to stop at its next segment end; a second one stops the
    process at once (the default action is restored)."""

    def __init__(self):
        self.received: int | None = None
        self.at = 0.0

    def __enter__(self):
        self._previous = {s: signal.signal(s, self._handle) for s in EXIT_CODES}
        return self

    def __exit__(self, *exc):
        for number, handler in self._previous.items():
            signal.signal(number, handler)

    def _handle(self, number, frame):
        self.received, self.at = number, time.monotonic()
        for other in EXIT_CODES:
            signal.signal(other, signal.SIG_DFL)
        print(f"\nctjax: {signal.Signals(number).name} received: checkpointing at the end of "
              "this segment; press Ctrl-C again to stop at once", file=sys.stderr, flush=True)

    def reason(self) -> str | None:
        return signal.Signals(self.received).name if self.received else None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if any(arg in ("-h", "--help", "help") for arg in argv):
        print(usage())
        return 0
    try:
        config = Config.parse(argv)
        from ctjax import devices, runner  # JAX: after the settings are checked

        devices.join_hosts()
        runner.use_compilation_cache()
        with Interrupts() as interrupts:
            console = Console(config, enabled=devices.is_first_process())
            runner.run(config, console, interrupts.reason)
    except UserError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2
    return EXIT_CODES[interrupts.received] if interrupts.received else 0


if __name__ == "__main__":
    raise SystemExit(main())
