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

from ctjax import config as configuration
from ctjax.config import Config
from ctjax.console import Console
from ctjax.errors import UserError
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


class Interrupts:
    """SIGINT and SIGTERM ask the run to stop at its next segment end; a second one stops the
    process at once (the default action is restored)."""

    def __init__(self, segment_steps: int):
        self.received: int | None = None
        self.at, self.segment_steps = 0.0, segment_steps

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
              f"this segment (at most {self.segment_steps} env steps away, a few seconds to a "
              "few minutes); press Ctrl-C again to stop at once, keeping the last checkpoint",
              file=sys.stderr, flush=True)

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
        with Interrupts(max(config.program.eval.every, config.program.train.warmup)) as interrupts:
            console = Console(config, enabled=devices.is_first_process())
            runner.run(config, console, interrupts.reason)
    except UserError as error:
        print(f"ctjax: error: {error}", file=sys.stderr)
        return 2
    return EXIT_CODES[interrupts.received] if interrupts.received else 0


if __name__ == "__main__":
    raise SystemExit(main())
