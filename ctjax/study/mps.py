"""CUDA MPS for the study runner: several programs on one card at once.

Each study program is bound by latency, so one alone leaves the card mostly idle. Under the
CUDA Multi-Process Service the processes of several programs share the card's SMs at once;
without it the driver time-slices them, which loses a third of one program's speed (the
concurrency issue's measurement on an H100). :class:`Daemon` starts ``nvidia-cuda-mps-control
-d`` with its pipe and log directories under the study's ``out/``, and stops it with
``quit``; the clients find it through ``CUDA_MPS_PIPE_DIRECTORY``.

An MPS client's fatal fault (an illegal address, say) ends every client of the server, and
the server refuses new ones until it restarts: :func:`client_fault` reads that from a run's
log, and the runner then restarts the daemon and runs those runs again.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

CONTROL = "nvidia-cuda-mps-control"
# What a CUDA client prints when the MPS server it used was ended or has faulted.
CLIENT_FAULTS = ("CUDA_ERROR_MPS", "MPS client", "MPS server", "mps server")


class MPSError(RuntimeError):
    """MPS could not start; the message is one line."""


class Daemon:
    """An MPS control daemon for one study, with its pipe and log directories in ``root``.
    ``environ()`` gives what a client process needs to reach it."""

    def __init__(self, root: Path, control: str = CONTROL):
        self.pipes, self.logs, self.control = root / "pipe", root / "log", control
        self.running = False

    def environ(self) -> dict[str, str]:
        return {"CUDA_MPS_PIPE_DIRECTORY": str(self.pipes.absolute()),
                "CUDA_MPS_LOG_DIRECTORY": str(self.logs.absolute())}

    def start(self) -> None:
        if shutil.which(self.control) is None:
            raise MPSError(f"{self.control} is not on PATH")
        self.pipes.mkdir(parents=True, exist_ok=True)
        self.logs.mkdir(parents=True, exist_ok=True)
        done = subprocess.run([self.control, "-d"], env={**os.environ, **self.environ()},
                              capture_output=True, text=True)
        if done.returncode != 0:
            reason = (done.stderr or done.stdout).strip().splitlines()
            raise MPSError(f"{self.control} -d failed ({done.returncode})"
                           + (f": {reason[-1]}" if reason else ""))
        self.running = True

    def stop(self) -> None:
        if not self.running:
            return
        subprocess.run([self.control], input="quit\n", env={**os.environ, **self.environ()},
                       capture_output=True, text=True)
        self.running = False

    def restart(self) -> None:
        self.stop()
        self.start()

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()


def client_fault(log: str) -> bool:
    """Whether a run's output says that its MPS server ended or faulted under it."""
    return any(mark in log for mark in CLIENT_FAULTS)
