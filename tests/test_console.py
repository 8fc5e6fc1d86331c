"""The terminal progress: the bar's ETA and rate come from the runner's learning seconds."""

from ctjax.config import Config
from ctjax.console import Console


def _segment(length, seconds):
    return {"event": "segment", "phase": "learn", "length": length, "seconds": seconds,
            "eval_rows": [], "train_rows": []}


def test_the_eta_counts_the_learning_seconds_that_the_runner_reports(capsys):
    # The runner's seconds leave out compile waits; the wall time here is nearly 0, so an ETA
    # from the bar's own clock would show no time left.
    config = Config.parse(["steps=1000", "train.warmup=100", "train.batch_size=16",
                           "eval.every=100", "seeds=2", "out=x"])
    console = Console(config)
    console(0, {"event": "start", "members": 2, "compiling": [], "out": "x"})
    console(100, {"event": "learning"})  # the bar starts at 200 member-steps of 2,000
    console(200, _segment(100, 2.0))  # 200 learned in 2 s, 1,600 left
    console(300, _segment(100, 6.0))  # 400 learned in 8 s, 1,400 left
    console.bar.refresh()
    shown = capsys.readouterr().err.replace("\r", "\n").splitlines()
    assert "ETA 00:28, 50.0 member-steps/s" in shown[-1]
    assert "600/2.00k" in shown[-1]
