"""The paper's study as data: which runs reproduce Table I and Figs 2-6, and where each stands.

One run per (env, learner). A SAC run holds SAC, SAC+c.t. and the SAC+c.t. ablations as
variants of one compiled program; a TD3 run holds TD3 and TD3+c.t. Every run uses the paper's
Table II settings (ctjax's defaults) and its protocol: 200k env steps, 10 deterministic
evaluation episodes every 5,000 steps, and a final window of evaluations at 196k-200k, since
the paper evaluates every 1,000 steps and smooths with a window of 5.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ctjax.settings import env_file_name

ENVS = ("cheetah", "walker", "hopper", "ant")
GYM_ENVS = tuple(f"gym/{env}" for env in ENVS)  # Gymnasium's v4 tasks on MJX
# Each task family's title and the prefix of its runs' names (gym/hopper's SAC run:
# gym-hopper-sac).
FAMILIES = {"": "Brax's MJX ports", "gym-": "Gymnasium's v4 tasks on MJX"}
# Each protocol's title and the prefix of its runs' names, before the family's
# (authors-gym-hopper-sac). The authors' is the ``protocol=authors`` preset of ctjax.config.
PROTOCOLS = {"": "ctjax's protocol", "authors-": "the authors' protocol"}
LEARNERS = ("sac", "td3")
BASE = {"sac": "sac", "td3": "td3"}
# The main c.t. variant of each learner; the paper's Table I row "+c.t." (tolerance m = 0.1).
MAIN = {"sac": "sac_ct", "td3": "td3_ct"}
ABLATIONS = {  # figure: variants beside SAC and SAC+c.t. (m = 0.1)
    "tolerance (Fig. 2)": ("sac_ct[ct.tolerance=0.05]", "sac_ct[ct.tolerance=0.15]"),
    "pairs and ratio (Fig. 5)": ("sac_ct[ct.pairs=random]", "sac_ct[ct.ratio=uniform]"),
    "fixed beta (Fig. 6)": tuple(f"sac_ct[ct.tune_beta=false ct.beta={b}]"
                                 for b in (0.3, 0.5, 0.7)),
}
VARIANTS = {
    "sac": ("sac", "sac_ct", *(label for labels in ABLATIONS.values() for label in labels)),
    "td3": ("td3", "td3_ct"),
}
# On Gymnasium's tasks a step takes 1.2-3.5x as long as on Brax's (STEP_MS); to keep each
# program short the SAC run holds the pairs-and-ratio ablation alone. A program that one GPU
# window still cannot hold runs to fewer steps (steps=...), which the report keeps out of
# Table I.
GYM_VARIANTS = {"sac": ("sac", "sac_ct", *ABLATIONS["pairs and ratio (Fig. 5)"]),
                "td3": VARIANTS["td3"]}
# Under the authors' protocol a run holds its learner and the learner's c.t. variant alone.
PROTOCOL_VARIANTS = {"sac": ("sac", "sac_ct"), "td3": VARIANTS["td3"]}
NAMES = {"td3": "TD3", "td3_ct": "TD3+c.t.", "sac": "SAC", "sac_ct": "SAC+c.t.",
         "sac_ct[ct.tolerance=0.05]": "SAC+c.t., m=0.05",
         "sac_ct[ct.tolerance=0.15]": "SAC+c.t., m=0.15",
         "sac_ct[ct.pairs=random]": "SAC+c.t., random pairs",
         "sac_ct[ct.ratio=uniform]": "SAC+c.t., uniform ratio",
         **{f"sac_ct[ct.tune_beta=false ct.beta={b}]": f"SAC+c.t., fixed beta={b}"
            for b in (0.3, 0.5, 0.7)}}
# The variants whose beta is tuned by Eqs. 4-5, whose beta and distance the report follows.
TUNED = ("sac_ct", "sac_ct[ct.tolerance=0.05]", "sac_ct[ct.tolerance=0.15]",
         "sac_ct[ct.pairs=random]", "td3_ct")
STEPS = 200_000  # a run's length under the study's protocol, and Table I's
PROTOCOL = (f"steps={STEPS}", "eval.every=5000", "eval.episodes=10", "eval.final_window=5",
            "eval.final_every=1000")


# ms per learning step of a SAC+c.t. program on one H200 at (20, 90) members, by (env,
# physics.impl) (experiments/results/warp-physics/); None: not timed (the Gymnasium tasks'
# JAX physics at 90 members), taken as the 20-member figure. The runner orders runs by these.
STEP_MS = {("hopper", "warp"): (2.43, 3.72), ("hopper", "jax"): (3.66, 3.97),
           ("walker", "warp"): (2.49, 3.86), ("walker", "jax"): (3.62, 4.43),
           ("ant", "warp"): (2.72, 4.21), ("ant", "jax"): (2.03, 3.47),
           ("cheetah", "warp"): (2.88, 4.30), ("cheetah", "jax"): (4.18, 5.21),
           ("gym/hopper", "warp"): (5.88, 7.62), ("gym/hopper", "jax"): (40.67, None),
           ("gym/walker", "warp"): (6.84, 8.98), ("gym/walker", "jax"): (56.37, None),
           ("gym/ant", "warp"): (9.41, 11.80), ("gym/ant", "jax"): (92.08, None),
           ("gym/cheetah", "warp"): (3.31, 4.67), ("gym/cheetah", "jax"): (16.06, None)}
# (observation, action) sizes, the same in both families; they size a program's replay buffers.
SIZES = {"hopper": (11, 3), "walker": (17, 6), "ant": (27, 8), "cheetah": (17, 6)}


@dataclass(frozen=True)
class StudyRun:
    name: str  # <env>-<learner> (gym/hopper: gym-hopper), also its directory in the study
    env: str
    learner: str
    argv: tuple[str, ...]  # the training overrides, without out=


def estimated_s(env: str, impl: str, members: int, steps: int,
                updates: str = "per_step") -> float:
    """The learning time a program of ``members`` is expected to take for ``steps`` under
    ``impl`` (jax or warp): :data:`STEP_MS` interpolated linearly in the members; a pair not
    timed counts as the slowest. Under ``updates="per_episode"`` each loop iteration steps the
    env or pays one update, and a chunk of ``eval.every`` (5,000) env steps is a scan of
    2 x 5,000 + one episode (1,000) iterations, each costing what a step of the per-step
    schedule does (both are computed)."""
    at_20, at_90 = STEP_MS.get((env, impl), max(STEP_MS.values(), key=lambda ms: ms[0]))
    at_90 = at_20 if at_90 is None else at_90
    iterations = 2.2 * steps if updates == "per_episode" else steps
    return iterations * (at_20 + (at_90 - at_20) * (members - 20) / 70) / 1000


def program_bytes(env: str, members: int, capacity: int) -> int:
    """About what a program holds on the card at its peak: its replay buffers (``capacity``
    float32 transitions s, a, r, s', d per member), a quarter more, and 0.5 GiB. The study's
    programs peaked so: hopper-sac at 2.6 GB with 1.9 GB of buffers, cheetah-sac at 3.7 GB
    with 3.0 (their summary.json)."""
    obs, action = SIZES[env.removeprefix("gym/")]
    buffers = members * capacity * (2 * obs + action + 2) * 4
    return int(1.25 * buffers) + (1 << 29)


def runs(envs=ENVS, learners=LEARNERS, seeds: int = 10, extra: tuple[str, ...] = (),
         protocol: str = ""):
    """The study's runs, every env's SAC run, then the TD3 runs (the runner starts the
    longest first), under ``protocol`` (a :data:`PROTOCOLS` prefix). ``extra`` overrides come
    last (e.g. a shorter ``steps=`` for a smoke test)."""
    out = []
    for learner in learners:
        for env in envs:
            if protocol:
                labels = PROTOCOL_VARIANTS[learner]
            else:
                labels = (GYM_VARIANTS if env in GYM_ENVS else VARIANTS)[learner]
            variants = ",".join(label.replace(" ", ",") for label in labels)
            given = {arg.partition("=")[0] for arg in extra}
            preset = (f"protocol={protocol.rstrip('-')}",) if protocol else ()
            base = [arg for arg in (*preset, f"env={env}", f"variants=[{variants}]",
                                    f"seeds={seeds}", *PROTOCOL)
                    if arg.partition("=")[0] not in given]
            name = f"{protocol}{env_file_name(env)}-{learner}"
            out.append(StudyRun(name, env, learner, (*base, *extra)))
    return out


def run_names() -> list[str]:
    """Every name a study's run can have, in the report's order: by protocol, then family,
    then env and learner (``hopper-sac``, ``gym-hopper-sac``, ``authors-hopper-sac``)."""
    return [f"{protocol}{family}{env}-{learner}" for protocol in PROTOCOLS
            for family in FAMILIES for env in ENVS for learner in LEARNERS]


def prefix(name: str) -> str:
    """The protocol and family prefix of a run's name: ``authors-gym-`` for
    ``authors-gym-hopper-sac``, ``""`` for ``hopper-sac``."""
    body = name.rsplit("-", 1)[0]
    return body[: len(body) - len(body.rsplit("-", 1)[-1])]


def counterpart(name: str) -> str | None:
    """The run that differs from run ``name`` in one factor, which a run shorter than the
    protocol is compared with: under the authors' protocol, the same family's run under ctjax's
    (``authors-gym-hopper-sac``: ``gym-hopper-sac``); else Brax's family's
    (``gym-hopper-sac``: ``hopper-sac``); ``None`` for a run of Brax's family under ctjax's
    protocol, which differs from none so."""
    protocol = next((p for p in PROTOCOLS if p and name.startswith(p)), "")
    if protocol:
        return name.removeprefix(protocol)
    return name.removeprefix(prefix(name)) if prefix(name) else None


def with_prefix(runs: dict, wanted: str) -> dict:
    """The runs (by name) whose names have the protocol and family prefix ``wanted`` ("":
    Brax's family under ctjax's protocol; :func:`prefix`)."""
    return {name: logs for name, logs in runs.items() if prefix(name) == wanted}


def title(prefix: str, env: str) -> str:
    """How a figure names ``env`` of the runs with name prefix ``prefix``: ``gym/hopper``, and
    another protocol than ctjax's after it in brackets."""
    protocol = next((p for p in PROTOCOLS if p and prefix.startswith(p)), "")
    family = prefix.removeprefix(protocol).replace("-", "/")
    return f"{family}{env}" + (f" ({PROTOCOLS[protocol]})" if protocol else "")


def families(names, protocol: str = "") -> list[str]:
    """The task families a report covers under ``protocol``, by run-name prefix
    (:data:`FAMILIES`): under ctjax's protocol the first always and each other once one of
    the run ``names`` has its prefix; under another, those the ``names`` have."""
    held = {prefix(name) for name in names}
    return [family for i, family in enumerate(FAMILIES)
            if protocol + family in held or (i == 0 and not protocol)]


def status(run_dir: Path) -> str:
    """``done`` (its summary says finished), ``stopped`` (a checkpoint to resume from) or
    ``pending`` (nothing to keep: never started, or killed before its first checkpoint)."""
    summary = run_dir / "summary.json"
    if summary.is_file() and json.loads(summary.read_text()).get("finished", True):
        return "done"
    checkpoints = run_dir / "checkpoints"
    if checkpoints.is_dir() and any(p.name.isdigit() for p in checkpoints.iterdir()):
        return "stopped"
    return "pending"


def tail(path: Path, size: int = 4096) -> str:
    """The last ``size`` bytes of the file at ``path``, as text."""
    with path.open("rb") as file:
        file.seek(0, 2)
        file.seek(max(0, file.tell() - size))
        return file.read().decode(errors="replace")


def progress(run_dir: Path) -> int:
    """The env steps the run has logged (the last row of ``train.csv``), 0 before any."""
    path = run_dir / "train.csv"
    if not path.is_file():
        return 0
    lines = tail(path).strip().splitlines()
    last = lines[-1].split(",")[0] if lines else ""
    return int(last) if last.isdigit() else 0


def write_manifest(out: Path, study: str, planned: list[StudyRun]) -> None:
    """Records the study's runs in ``out/manifest.json``; a study directory holds one study,
    so a second call with other runs or settings is refused (``ValueError``)."""
    manifest = {"study": study, "runs": [{"name": r.name, "argv": list(r.argv)} for r in planned]}
    path = out / "manifest.json"
    if path.is_file():
        saved = json.loads(path.read_text())
        if saved != manifest:
            raise ValueError(f"out={str(out)!r} holds another study (manifest.json differs); "
                             "allowed: the same arguments, or a new directory")
        return
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(manifest, indent=2) + "\n")


def read_manifest(out: Path) -> list[StudyRun]:
    saved = json.loads((out / "manifest.json").read_text())
    planned = []
    for entry in saved["runs"]:
        learner = entry["name"].rsplit("-", 1)[1]
        env = next(arg.split("=", 1)[1] for arg in entry["argv"] if arg.startswith("env="))
        planned.append(StudyRun(entry["name"], env, learner, tuple(entry["argv"])))
    return planned

# A few seconds of learning per run, for smoke tests on any device (a CPU included).
SMOKE = ("steps=120", "train.warmup=40", "eval.every=40", "eval.final_window=2",
         "eval.final_every=40", "train.batch_size=16", "train.hidden_size=16", "eval.episodes=2",
         "physics.episode_length=20")
