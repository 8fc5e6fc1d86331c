"""ctjax's Gymnasium-family tasks checked against Gymnasium itself (CPU MuJoCo): states from a
Gymnasium trajectory under random actions, each stepped once by both with the same action.
Used by the tests and by ``experiments/bench.py solver``; needs ``gymnasium[mujoco]``.

    python -m ctjax.tasks.gym_check --count 1000 --impl warp --out one-step-warp.json
"""

from __future__ import annotations

import warnings

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from ctjax.tasks import physics
from ctjax.tasks.gym import TASKS, GymPhysics, load_model, make_env
from ctjax.tasks.interface import EnvState

GYMNASIUM_IDS = {"hopper": "Hopper-v4", "walker": "Walker2d-v4", "ant": "Ant-v4",
                 "cheetah": "HalfCheetah-v4"}


CONES = {"xml": None, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}  # the models' own: pyramidal


def gymnasium_env(name: str, cone: str = "xml"):
    """Gymnasium's task ``name``, its model's friction cone set to ``cone`` (:data:`CONES`)."""
    import gymnasium

    with warnings.catch_warnings():  # v4 is what the paper's tasks are; v5 changed them
        warnings.simplefilter("ignore")
        env = gymnasium.make(GYMNASIUM_IDS[name])
    if CONES[cone] is not None:
        env.unwrapped.model.opt.cone = CONES[cone]
    return env


def trajectory(name: str, count: int, seed: int = 0, cone: str = "xml") -> dict[str, np.ndarray]:
    """``count`` transitions of Gymnasium's task under uniformly random actions (reset where an
    episode ends): the MuJoCo state before each step, the action, and what the step returned."""
    env = gymnasium_env(name, cone)
    model, data = env.unwrapped.model, env.unwrapped.data
    body = TASKS[name].forward_body
    body = model.body(body).id if body else None
    env.reset(seed=seed)
    env.action_space.seed(seed)
    rows = {key: [] for key in ("qpos", "qvel", "qacc_warmstart", "time", "forward_xy",
                                "action", "obs", "reward", "terminated", "truncated")}
    while len(rows["action"]) < count:
        rows["qpos"].append(data.qpos.copy())
        rows["qvel"].append(data.qvel.copy())
        rows["qacc_warmstart"].append(data.qacc_warmstart.copy())
        rows["time"].append(data.time)
        rows["forward_xy"].append(data.xpos[body, :2].copy() if body is not None
                                  else np.zeros(2))
        action = env.action_space.sample()
        obs, reward, terminated, truncated, _ = env.step(action)
        for key, value in (("action", action), ("obs", obs), ("reward", reward),
                           ("terminated", terminated), ("truncated", truncated)):
            rows[key].append(value)
        if terminated or truncated:
            env.reset()
    return {key: np.asarray(value) for key, value in rows.items()}


def states_of(rows: dict[str, np.ndarray], obs_size: int, t: int = 0) -> EnvState:
    """ctjax env states (a leading batch axis) holding the MuJoCo states of ``rows``."""
    count = len(rows["action"])
    physics = GymPhysics(
        qpos=jnp.asarray(rows["qpos"], jnp.float32), qvel=jnp.asarray(rows["qvel"], jnp.float32),
        act=jnp.zeros((count, 0)), qacc_warmstart=jnp.asarray(rows["qacc_warmstart"],
                                                              jnp.float32),
        time=jnp.asarray(rows["time"], jnp.float32),
        forward_xy=jnp.asarray(rows["forward_xy"], jnp.float32))
    return EnvState(physics=physics, obs=jnp.zeros((count, obs_size)),
                    t=jnp.full(count, t, jnp.int32), episode_return=jnp.zeros(count),
                    nonfinite=jnp.zeros(count, jnp.int32), overflow=jnp.zeros(count, jnp.int32))


def one_step_errors(name: str, count: int = 200, seed: int = 0, iterations=None,
                    ls_iterations=None, impl: str = "jax", cone: str = "xml") -> dict:
    """Each state's error of ctjax's next observation (max over its entries) and reward, and
    whether ``terminated`` agrees, against Gymnasium's, both with the friction ``cone`` of
    :data:`CONES`; ``overflow``: whether the step ran out of MuJoCo Warp's capacity."""
    rows = trajectory(name, count, seed, cone)
    model = load_model(name)
    if CONES[cone] is not None:
        model.opt.cone = CONES[cone]
    env = make_env(name, iterations, ls_iterations, impl=impl, worlds=count, model=model)
    states = states_of(rows, env.obs_size)
    out_state, out = jax.jit(jax.vmap(env.advance))(states,
                                                    jnp.asarray(rows["action"], jnp.float32))
    out_state, out = jax.device_get((out_state, out))
    return {"obs": np.abs(out.next_obs - rows["obs"]).max(axis=1),
            "reward": np.abs(out.reward - rows["reward"]),
            "terminated_agrees": out.terminated == rows["terminated"],
            "terminated": rows["terminated"], "finite": out.finite,
            "overflow": np.asarray(out_state.overflow) > 0}


def summary(errors: dict) -> dict:
    """The maxima and medians of :func:`one_step_errors` and its count of disagreements."""
    return {"obs_error_max": float(errors["obs"].max()),
            "obs_error_median": float(np.median(errors["obs"])),
            "reward_error_max": float(errors["reward"].max()),
            "reward_error_median": float(np.median(errors["reward"])),
            "terminated_disagreements": int((~errors["terminated_agrees"]).sum()),
            "terminal_states": int(errors["terminated"].sum()),
            "overflows": int(errors["overflow"].sum())}


def main(argv: list[str] | None = None) -> None:
    """``python -m ctjax.tasks.gym_check [--count N] [--impl auto|jax|warp] [--cone
    xml|elliptic] [--out FILE] [NAME ...]``: the one-step errors of each task (default: all
    four) as a table, and as JSON rows in ``--out``. ``--cone elliptic`` gives both sides
    elliptic friction cones, where the ant's pyramidal-cone difference (a capsule's contact
    frame) does not arise."""
    import argparse
    import datetime
    import json
    import platform

    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(TASKS))
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--impl", default="auto", choices=physics.IMPLS)
    parser.add_argument("--cone", default="xml", choices=tuple(CONES))
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    rows = []
    print("| task | states | obs error max | median | reward error max | median | "
          "terminated disagrees | overflows |\n| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in args.names:
        impl = physics.resolve(args.impl, f"gym/{name}")
        row = {"task": f"gym/{name}", "states": args.count, "impl": impl, "cone": args.cone,
               **summary(one_step_errors(name, args.count, impl=impl, cone=args.cone))}
        rows.append(row)
        print(f"| {row['task']} | {args.count} | {row['obs_error_max']:.2e} | "
              f"{row['obs_error_median']:.2e} | {row['reward_error_max']:.2e} | "
              f"{row['reward_error_median']:.2e} | {row['terminated_disagreements']} of "
              f"{row['terminal_states']} terminal | {row['overflows']} |", flush=True)
    if args.out:
        import gymnasium

        meta = {"date": datetime.date.today().isoformat(), "machine": platform.processor()
                or platform.machine(), "device": jax.devices()[0].device_kind,
                **physics.versions(), "gymnasium": gymnasium.__version__,
                "matmul_precision": str(jax.config.jax_default_matmul_precision)}
        with open(args.out, "w") as file:
            json.dump({**meta, "rows": rows}, file, indent=2)


if __name__ == "__main__":
    main()
