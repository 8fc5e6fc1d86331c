"""The paper's study: its runs, their states on disk, the manifest, and the report's statistics
checked against small numpy references."""

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from ctjax import config, reproduce, schedule
from ctjax.study import plan as study
from ctjax.study import figures, report, runner

RESULTS = Path(__file__).resolve().parents[1] / "experiments" / "results" / "paper"


def test_the_study_holds_nine_sac_and_two_td3_variants_per_env():
    planned = study.runs(seeds=10)
    assert [r.name for r in planned] == [f"{e}-{l}" for l in ("sac", "td3") for e in study.ENVS]
    sac = config.parse([*planned[0].argv, "out=x"]).program
    td3 = config.parse([*planned[-1].argv, "out=x"]).program
    assert len(sac.variants) == 9 and sac.labels[:2] == ("sac", "sac_ct")
    assert "sac_ct[ct.tune_beta=false ct.beta=0.3]" in sac.labels
    assert td3.labels == ("td3", "td3_ct") and td3.learner == "td3"
    assert (sac.steps, sac.eval.every, sac.eval.episodes, sac.seeds) == (200_000, 5000, 10, 10)
    assert schedule.evaluation_steps(sac)[-6:] == [195_000, 196_000, 197_000, 198_000, 199_000,
                                                 200_000]


def test_a_run_is_pending_until_its_first_checkpoint_and_done_once_summarised(tmp_path):
    run_dir = tmp_path / "hopper-sac"
    assert study.status(run_dir) == "pending"
    (run_dir / "checkpoints" / "tmp-123").mkdir(parents=True)  # an unfinished write
    assert study.status(run_dir) == "pending"
    (run_dir / "checkpoints" / "50000").mkdir()
    assert study.status(run_dir) == "stopped"
    (run_dir / "train.csv").write_text("step,member\n5000,0\n10000,0\n")
    assert study.progress(run_dir) == 10000
    (run_dir / "summary.json").write_text('{"finished": false}')
    assert study.status(run_dir) == "stopped"
    (run_dir / "summary.json").write_text('{"finished": true}')
    assert study.status(run_dir) == "done"


def test_a_study_directory_refuses_another_study(tmp_path):
    study.write_manifest(tmp_path, "table1", study.runs(("hopper",), ("sac",), 10))
    study.write_manifest(tmp_path, "table1", study.runs(("hopper",), ("sac",), 10))  # same: ok
    assert [r.name for r in study.read_manifest(tmp_path)] == ["hopper-sac"]
    with pytest.raises(ValueError, match="another study"):
        study.write_manifest(tmp_path, "table1", study.runs(("hopper",), ("sac",), 4))


@pytest.mark.parametrize("argv, message", [
    (["table1", "seeds=10"], "out= is required"),
    (["table1", "out=x", "envs=hopper,pong"], "envs='hopper,pong' is not allowed"),
    (["table1", "out=x", "seeds=0"], "seeds=0 must be positive"),
    (["table1", "out=x", "steps=many"], "steps='many'"),
    (["table1", "out=x", "protocol=theirs"], "protocol='theirs' is not allowed"),
    (["table1", "out=x", "envs=gym/hopper", "runs=hopper-sac"],
     "runs='hopper-sac' is not allowed; allowed: a comma-separated subset of gym-hopper-sac,"),
    (["tables"], "usage: python -m ctjax.reproduce"),
    (["report", "missing"], "'missing' is not a directory"),
    (["report", "."], "no finished run under '.'"),
])
def test_bad_study_input_is_one_line_and_writes_nothing(argv, message, tmp_path, capsys,
                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert reproduce.main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not any(tmp_path.iterdir())


def test_runs_keeps_the_named_runs_of_the_envs_and_learners():
    _, planned = reproduce.planned_runs(
        ["out=x", "envs=gym/hopper,gym/walker", "runs=gym-walker-td3,gym-hopper-sac", "steps=9"])
    assert [r.name for r in planned] == ["gym-hopper-sac", "gym-walker-td3"]
    assert planned[1].argv[-1] == "steps=9" and "env=gym/walker" in planned[1].argv
    _, every = reproduce.planned_runs(["out=x", "envs=gym/hopper,gym/walker"])
    assert len(every) == 4


def test_the_visible_gpus_are_the_study_s():
    assert runner.gpu_ids(None, {"CUDA_VISIBLE_DEVICES": "2,3"}) == ["2", "3"]
    assert runner.gpu_ids(1, {"CUDA_VISIBLE_DEVICES": "2,3"}) == ["2"]
    assert runner.gpu_ids(None, {"CUDA_VISIBLE_DEVICES": ""}) == []


def test_iqm_is_the_mean_of_the_middle_half():
    x = np.array([9.0, 1.0, 5.0, 3.0, 100.0, 7.0, -50.0, 4.0])
    middle = np.sort(x)[2:6]
    assert report.iqm(x) == pytest.approx(middle.mean())


def test_probability_of_improvement_counts_pairs_with_ties_as_half():
    a, b = np.array([1.0, 2.0, 3.0, 3.0]), np.array([0.0, 3.0, 5.0])
    pairs = [(x > y) + 0.5 * (x == y) for x in a for y in b]
    assert report.probability_of_improvement(a, b) == pytest.approx(np.mean(pairs))


def test_difference_ci_matches_a_numpy_percentile_bootstrap():
    rng = np.random.default_rng(1)
    a, b = rng.normal(10.0, 3.0, 10), rng.normal(8.0, 3.0, 10)
    draws = [rng.choice(a, a.size).mean() - rng.choice(b, b.size).mean() for _ in range(20000)]
    low, high = np.percentile(draws, [2.5, 97.5])
    got = report.mean_difference_ci(a, b)
    assert got[0] == pytest.approx(low, abs=0.15) and got[1] == pytest.approx(high, abs=0.15)
    assert got[0] < a.mean() - b.mean() < got[1]


@pytest.mark.parametrize("low, high, paper, expected", [
    (10, 50, 100, "reproduced"), (-50, -10, 100, "reversed"), (-10, 50, 100, "not shown")])
def test_verdicts_follow_the_sign_of_the_ci(low, high, paper, expected):
    assert report.verdict(low, high, paper) == expected


def test_scores_average_each_seed_over_the_final_window(tmp_path):
    run_dir = tmp_path / "hopper-sac"
    run_dir.mkdir()
    cfg = {"steps": 30, "eval.final_window": 2, "eval.final_every": 10}
    (run_dir / "config.json").write_text(json.dumps(cfg))
    rows = ["step,member,seed,variant,return_mean,return_std"]
    for step, returns in ((10, (0, 0)), (20, (1, 2)), (30, (3, 6))):
        rows += [f"{step},{m},{m},sac,{r},0" for m, r in enumerate(returns)]
    (run_dir / "eval.csv").write_text("\n".join(rows) + "\n")
    (run_dir / "train.csv").write_text("step,member,seed,variant,phase,beta,distance\n")
    logs = report.load_run(run_dir)
    assert logs.final_window == [20, 30] and logs.finished
    np.testing.assert_allclose(logs.scores("sac"), [2.0, 4.0])


def test_the_effect_during_learning_compares_the_seeds_at_each_evaluated_step(tmp_path):
    run_dir = tmp_path / "ant-sac"
    run_dir.mkdir()
    rows = ["step,member,seed,variant,return_mean,return_std"]
    for step in (25_000, 100_000, 150_000):  # 50k never evaluated
        for seed in range(4):
            lead = 100.0 if step == 25_000 else 0.0
            rows += [f"{step},{seed},{seed},sac,{10.0 * seed},0",
                     f"{step},{seed + 4},{seed},sac_ct,{10.0 * seed + lead},0"]
    (run_dir / "eval.csv").write_text("\n".join(rows) + "\n")
    (run_dir / "train.csv").write_text("step,member,seed,variant,phase,beta,distance\n")
    (run_dir / "config.json").write_text(json.dumps({"steps": 150_000}))
    row = report.during_learning({"ant-sac": report.load_run(run_dir)}).splitlines()[4]
    seeds = np.arange(4) * 10.0
    lead = "+100 [{:+.0f}, {:+.0f}]".format(*report.mean_difference_ci(seeds + 100, seeds))
    tie = "+0 [{:+.0f}, {:+.0f}]".format(*report.mean_difference_ci(seeds, seeds))
    assert row == f"| ant | SAC | {lead} | not evaluated | {tie} | {tie} |"


def test_the_report_rebuilds_the_committed_table_byte_for_byte(tmp_path):
    written = reproduce.build_report(RESULTS, tmp_path, figures=False)
    assert (written / "table1.md").read_bytes() == (RESULTS / "report" / "table1.md").read_bytes()


def test_a_gymnasium_task_gets_a_flat_run_directory_and_keeps_its_env_in_the_manifest(tmp_path):
    planned = study.runs(("gym/hopper", "hopper"), ("sac",), seeds=2)
    assert [r.name for r in planned] == ["gym-hopper-sac", "hopper-sac"]
    study.write_manifest(tmp_path, "table1", planned)
    assert study.read_manifest(tmp_path) == planned


def test_a_gymnasium_family_run_gets_its_own_table_and_curves_beside_the_brax_one(tmp_path):
    study_dir = tmp_path / "study"
    for name in ("hopper-sac", "gym-hopper-sac"):  # the committed run, twice, for the layout
        shutil.copytree(RESULTS / "hopper-sac", study_dir / name)
    written = reproduce.build_report(study_dir, tmp_path / "report")
    text = (written / "table1.md").read_text()
    brax, gym = text.split("## Gymnasium's v4 tasks on MJX\n")
    assert "Finished runs: hopper-sac, gym-hopper-sac." in brax
    for part in (brax, gym):
        assert "| SAC+c.t. | not run (8218 ± 440) | not run (2688 ± 860) | 1769 ± 804" in part
        assert "| hopper | SAC | -100 [-753, +552] | 0.49 | +1406 | not shown | no |" in part
    assert (written / "curves-gym-sac.png").is_file() and (written / "curves-sac.png").is_file()


def test_a_family_section_lists_its_own_runs_and_only_the_ablations_they_hold(tmp_path):
    study_dir = tmp_path / "study"
    shutil.copytree(RESULTS / "hopper-sac", study_dir / "hopper-sac")
    shutil.copytree(RESULTS / "gym-cheetah-sac", study_dir / "gym-cheetah-sac")
    written = reproduce.build_report(study_dir, tmp_path / "report")
    brax, gym = (written / "table1.md").read_text().split("## Gymnasium's v4 tasks on MJX\n")
    ablation_rows = [line for line in gym.splitlines() if line.startswith("| cheetah | sac")]
    assert [row.split(" | ")[1] for row in ablation_rows] == list(study.GYM_VARIANTS["sac"])
    assert "| gym-cheetah-sac | sac_ct |" in gym and "gym-cheetah-sac" not in brax.split(
        "### beta and the distance")[1]
    assert (written / "ablations-gym.png").is_file() and (written / "beta-gym.png").is_file()


def test_the_difference_of_two_effects_matches_a_numpy_percentile_bootstrap():
    rng = np.random.default_rng(2)
    a, b, c, d = (rng.normal(mean, 2.0, 10) for mean in (12.0, 8.0, 9.0, 8.0))
    draws = [(rng.choice(a, 10).mean() - rng.choice(b, 10).mean())
             - (rng.choice(c, 10).mean() - rng.choice(d, 10).mean()) for _ in range(20000)]
    low, high = np.percentile(draws, [2.5, 97.5])
    got = report.difference_of_effects_ci(a, b, c, d)
    assert got[0] == pytest.approx(low, abs=0.15) and got[1] == pytest.approx(high, abs=0.15)


def test_the_family_comparison_sets_each_familys_effect_beside_the_other(tmp_path):
    """The committed hopper SAC run as the Brax family's, and a Gymnasium one in which c.t.
    gains 500 more on every seed: the change is +500, and its CI is the four groups'."""
    runs = {"hopper-sac": report.load_run(RESULTS / "hopper-sac")}
    gym_dir = tmp_path / "gym-hopper-sac"
    shutil.copytree(RESULTS / "hopper-sac", gym_dir)
    rows = (gym_dir / "eval.csv").read_text().splitlines()
    lifted = [rows[0]] + [",".join(cells[:4] + [str(float(cells[4]) + 500)] + cells[5:])
                          if cells[3] == "sac_ct" else row
                          for row in rows[1:] for cells in [row.split(",")]]
    (gym_dir / "eval.csv").write_text("\n".join(lifted) + "\n")
    runs["gym-hopper-sac"] = report.load_run(gym_dir)
    row = report.family_comparison(runs, "gym-").splitlines()[4]
    brax = runs["hopper-sac"]
    a, b = brax.scores("sac_ct"), brax.scores("sac")
    change = report.difference_of_effects_ci(a + 500, b, a, b)
    assert row.startswith("| hopper | SAC | -100 [-753, +552] | +400 [")
    assert f"| +500 [{change[0]:+.0f}, {change[1]:+.0f}] |" in row


def test_the_authors_protocol_runs_hold_the_learner_and_its_ct_variant_under_the_preset():
    planned = study.runs(("hopper", "gym/ant"), ("sac", "td3"), seeds=3, protocol="authors-")
    assert [r.name for r in planned] == ["authors-hopper-sac", "authors-gym-ant-sac",
                                         "authors-hopper-td3", "authors-gym-ant-td3"]
    program = config.parse([*planned[1].argv, "out=unused"]).program
    assert program.env == "gym/ant" and program.labels == ("sac", "sac_ct")
    assert (program.train.warmup, program.train.updates, program.train.hidden_layers) == (
        0, "per_episode", 3)
    assert [study.prefix(r.name) for r in planned] == ["authors-", "authors-gym-"] * 2


def test_the_protocol_factor_sets_the_authors_effect_beside_ctjax_s(tmp_path):
    """The committed hopper SAC run under both protocols, and the Gymnasium cheetah run under
    ctjax's alone: the authors' section covers Brax's family only, and the change of two
    identical effects is 0."""
    for source, name in (("hopper-sac", "hopper-sac"), ("hopper-sac", "authors-hopper-sac"),
                         ("gym-cheetah-sac", "gym-cheetah-sac")):
        shutil.copytree(RESULTS / source, tmp_path / "study" / name)
    written = reproduce.build_report(tmp_path / "study", tmp_path / "report")
    text = (written / "table1.md").read_text()
    assert "## Brax's MJX ports, under the authors' protocol\n" in text
    assert "Gymnasium's v4 tasks on MJX, under" not in text
    factor = text.split("### The c.t. effect under ctjax's protocol and under the authors'")[1]
    rows = [line for line in factor.splitlines() if line.startswith("| hopper")]
    assert len(rows) == 1 and rows[0].startswith(
        "| hopper | SAC | -100 [-753, +552] | -100 [-753, +552] | +0 [")
    assert (written / "curves-authors-sac.png").is_file()
    assert (written / "beta-authors.png").is_file()


def test_the_study_command_s_help_prints_its_usage(capsys):
    assert reproduce.main(["--help"]) == 0
    assert "python -m ctjax.reproduce table1 out=runs/paper" in capsys.readouterr().out


def test_a_figure_names_the_variants_whose_lines_lie_under_anothers():
    runs = {"sac_ct": {5: np.array([1.0, 2.0])}, "m=0.05": {5: np.array([1.0, 2.0])},
            "random": {5: np.array([1.0, 2.5])}, "m=0.15": {5: np.array([1.0, 2.0])},
            "fewer steps": {}}
    assert figures.same_as(runs) == {"m=0.05": "sac_ct", "m=0.15": "sac_ct"}


def _cut(source: Path, to: Path, steps: int) -> None:
    """A copy of the run ``source`` as if it had stopped its protocol at ``steps``."""
    to.mkdir(parents=True)
    for name in ("eval.csv", "train.csv"):
        lines = (source / name).read_text().splitlines(keepends=True)
        head = lines[0].split(",").index("step")
        (to / name).write_text("".join([lines[0], *(line for line in lines[1:]
                                                    if int(line.split(",")[head]) <= steps)]))
    cfg = json.loads((source / "config.json").read_text())
    (to / "config.json").write_text(json.dumps({**cfg, "steps": steps, "eval.final_window": 1}))
    shutil.copy(source / "members.csv", to / "members.csv")


def test_a_run_shorter_than_the_protocol_is_kept_out_of_table1_and_compared_at_its_step(
        tmp_path):
    study_dir = tmp_path / "study"
    shutil.copytree(RESULTS / "hopper-td3", study_dir / "hopper-td3")
    _cut(RESULTS / "gym-hopper-td3", study_dir / "gym-hopper-td3", 100_000)
    text = (reproduce.build_report(study_dir, tmp_path / "report", figures=False)
            / "table1.md").read_text()
    assert "## Gymnasium's v4 tasks on MJX" not in text  # no Table I of the shorter run
    table1, shorter = text.split("## Runs shorter than the protocol's 200k steps\n")
    assert "Finished runs: hopper-td3, gym-hopper-td3." in table1
    (row,) = [line for line in shorter.splitlines() if line.startswith("| gym-hopper-td3 |")]
    effects = []
    for run in ("gym-hopper-td3", "hopper-td3"):
        with open(RESULTS / run / "eval.csv", newline="") as file:
            rows = [r for r in csv.DictReader(file) if r["step"] == "100000"]
        mean = {v: np.mean([float(r["return_mean"]) for r in rows if r["variant"] == v])
                for v in ("td3", "td3_ct")}
        effects.append(mean["td3_ct"] - mean["td3"])
    cells = row.split(" | ")
    assert cells[1] == "100000" and cells[3] == "hopper-td3"
    assert [float(cells[i].split(" [")[0]) for i in (2, 4, 5)] == pytest.approx(
        [effects[0], effects[1], effects[0] - effects[1]], abs=0.5)


def test_a_shorter_run_under_the_authors_protocol_is_set_against_its_family_under_ctjax_s(
        tmp_path):
    """A copy of gym-hopper-td3 cut at 100k, named as if it ran under the authors' protocol:
    set against gym-hopper-td3 (one factor apart), not Brax's hopper-td3, so the change is 0."""
    study_dir = tmp_path / "study"
    for run in ("hopper-td3", "gym-hopper-td3"):
        shutil.copytree(RESULTS / run, study_dir / run)
    _cut(RESULTS / "gym-hopper-td3", study_dir / "authors-gym-hopper-td3", 100_000)
    text = report.markdown(report.load_study(study_dir))
    shorter = text.split("## Runs shorter than the protocol's 200k steps\n")[1]
    (row,) = [line for line in shorter.splitlines() if line.startswith("| authors-gym-hopper")]
    cells = row.split(" | ")
    assert cells[3] == "gym-hopper-td3" and cells[2] == cells[4]
    assert cells[5].startswith("+0 [")


@pytest.mark.parametrize("name, against", [
    ("authors-gym-ant-sac", "gym-ant-sac"), ("authors-hopper-sac", "hopper-sac"),
    ("gym-ant-sac", "ant-sac"), ("hopper-td3", None)])
def test_a_run_s_counterpart_differs_from_it_in_one_factor(name, against):
    assert study.counterpart(name) == against
