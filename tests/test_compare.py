"""Two studies side by side: how their logs agree, and the c.t. effect in each, checked on
copies of a committed run whose returns are changed by known amounts."""

import csv
import shutil
from pathlib import Path

import pytest

from ctjax import reproduce
from ctjax.study import compare

RESULTS = Path(__file__).resolve().parents[1] / "experiments" / "results" / "paper"
RUN = "gym-walker-td3"  # 20 members: TD3 and TD3+c.t., 10 seeds


def _rewrite(path: Path, change) -> None:
    """``path``'s CSV rows through ``change(rows) -> rows``."""
    with path.open(newline="") as file:
        rows = list(csv.DictReader(file))
    fields = list(rows[0])
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=fields)
        writer.writeheader()
        writer.writerows(change(rows))


def _study(root: Path, shift=None, scale: float = 1.0, stopped_at: int | None = None) -> Path:
    """A study holding a copy of :data:`RUN`, each evaluation return times ``scale`` plus
    ``shift(row)``, and with ``stopped_at`` its logs cut after that step, as a time limit
    leaves them."""
    shutil.copytree(RESULTS / RUN, root / RUN)
    if shift or scale != 1.0:
        def changed(rows):
            for row in rows:
                added = shift(row) if shift else 0.0
                if added or scale != 1.0:  # the other rows keep their text
                    row["return_mean"] = f"{float(row['return_mean']) * scale + added:.6f}"
            return rows
        _rewrite(root / RUN / "eval.csv", changed)
    if stopped_at is not None:
        for log in ("eval.csv", "train.csv"):
            _rewrite(root / RUN / log,
                     lambda rows: [row for row in rows if int(row["step"]) <= stopped_at])
    return root


def _row(text: str) -> list[str]:
    line = next(line for line in text.splitlines() if line.startswith(f"| {RUN} "))
    return [cell.strip() for cell in line.strip("|").split("|")]


def test_copies_match_bit_for_bit_and_keep_their_effect(tmp_path):
    text = compare.markdown(_study(tmp_path / "a"), _study(tmp_path / "b"))
    row = _row(text)
    assert row[1:3] == ["bit for bit", "0"]
    assert row[3] == row[5] and row[4] == row[6] == "not shown"
    assert row[7].startswith("+0 [")


def test_returns_a_millionth_apart_match_to_rounding(tmp_path):
    row = _row(compare.markdown(_study(tmp_path / "a"), _study(tmp_path / "b", scale=1 + 1e-6)))
    assert row[1] == "to rounding"
    assert 0 < float(row[2]) < 0.01


def test_a_changed_seed_matches_not_at_all_and_moves_the_effect_by_its_share(tmp_path):
    """Seed 3 of TD3+c.t. gains 2,000 at every evaluation: the effect moves by 2,000 / 10."""
    bump = lambda row: 2000.0 if (row["variant"], row["seed"]) == ("td3_ct", "3") else 0.0
    row = _row(compare.markdown(_study(tmp_path / "a"), _study(tmp_path / "b", shift=bump)))
    assert row[1] == "not at all"
    assert float(row[2]) == pytest.approx(2000, abs=1e-3)
    first, second = (float(cell.split(" ")[0]) for cell in (row[3], row[5]))
    assert second - first == pytest.approx(200, abs=1)
    assert row[7].startswith("+200 [")


def test_a_run_cut_short_is_compared_up_to_the_last_step_both_logged(tmp_path):
    """The full run's returns after 100k differ; the cut run's logs end at 100k: the rows both
    have still match bit for bit, and a change at 100k itself is found."""
    late = lambda row: 500.0 if int(row["step"]) > 100_000 else 0.0
    text = compare.markdown(_study(tmp_path / "a", shift=late),
                            _study(tmp_path / "b", stopped_at=100_000))
    assert "compared up to the last step" in text and "c.t. effect, first" not in text
    assert _row(text)[1:] == ["100000", "bit for bit", "0"]
    at_cut = lambda row: 7.0 if int(row["step"]) == 100_000 and row["seed"] == "3" else 0.0
    text = compare.markdown(_study(tmp_path / "c", shift=at_cut),
                            _study(tmp_path / "d", stopped_at=100_000))
    assert _row(text)[2:] == ["not at all", "7"]


def test_the_command_prints_the_table_or_writes_it(tmp_path, capsys):
    one, two = _study(tmp_path / "a"), _study(tmp_path / "b")
    assert reproduce.main(["compare", str(one), str(two)]) == 0
    assert f"| {RUN} | bit for bit |" in capsys.readouterr().out
    assert reproduce.main(["compare", str(one), str(two), f"to={tmp_path / 'c.md'}"]) == 0
    assert f"| {RUN} | bit for bit |" in (tmp_path / "c.md").read_text()


@pytest.mark.parametrize("second, message", [
    ("missing", "'{root}/missing' is not a directory"),
    ("empty", "no run has logs in both"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, second, message):
    (tmp_path / "empty").mkdir()
    one = _study(tmp_path / "a")
    target = tmp_path / "c.md"
    assert reproduce.main(["compare", str(one), str(tmp_path / second), f"to={target}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message.format(root=tmp_path) in err
    assert not target.exists()

