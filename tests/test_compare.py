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


def _study(root: Path, shift=None, scale: float = 1.0) -> Path:
    """A study holding a copy of :data:`RUN`, each evaluation return times ``scale`` plus
    ``shift(row)``."""
    shutil.copytree(RESULTS / RUN, root / RUN)
    path = root / RUN / "eval.csv"
    with path.open(newline="") as file:
        rows = list(csv.DictReader(file))
    if shift or scale != 1.0:
        for row in rows:
            added = shift(row) if shift else 0.0
            row["return_mean"] = f"{float(row['return_mean']) * scale + added:.6f}"
        with path.open("w", newline="") as file:
            writer = csv.DictWriter(file, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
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


def test_the_command_prints_the_table_or_writes_it(tmp_path, capsys):
    one, two = _study(tmp_path / "a"), _study(tmp_path / "b")
    assert reproduce.main(["compare", str(one), str(two)]) == 0
    assert f"| {RUN} | bit for bit |" in capsys.readouterr().out
    assert reproduce.main(["compare", str(one), str(two), f"to={tmp_path / 'c.md'}"]) == 0
    assert f"| {RUN} | bit for bit |" in (tmp_path / "c.md").read_text()


@pytest.mark.parametrize("second, message", [
    ("missing", "'{root}/missing' is not a directory"),
    ("empty", "no run finished in both"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, second, message):
    (tmp_path / "empty").mkdir()
    one = _study(tmp_path / "a")
    target = tmp_path / "c.md"
    assert reproduce.main(["compare", str(one), str(tmp_path / second), f"to={target}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message.format(root=tmp_path) in err
    assert not target.exists()

