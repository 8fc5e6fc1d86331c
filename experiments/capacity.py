"""The most contacts and constraint rows one world of each task has, measured with MuJoCo's own
C step: MuJoCo Warp's fixed allocation (``ctjax/tasks/physics.py``'s ``CAPACITY``) is sized
from these.

Each task's model (Brax's MJX port with the solver options Brax sets, or Gymnasium's XML) runs
``--episodes`` episodes of ``--steps`` env steps under uniformly random actions from a noisy
start, with no termination: a body that falls stays down and keeps stepping, which is where
most geoms touch the floor.

    python experiments/capacity.py --out experiments/results/warp-capacity/capacity.json
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform

import mujoco
import numpy as np

from ctjax.tasks import brax_mjx
from ctjax.tasks import gym as gym_tasks
from ctjax.tasks import physics

BRAX = ("hopper", "walker", "ant", "cheetah")


def model_and_frames(task: str) -> tuple[mujoco.MjModel, int]:
    if task.startswith("gym/"):
        name = task[len("gym/"):]
        return gym_tasks.load_model(name), gym_tasks.TASKS[name].frame_skip
    env = brax_mjx.brax_environment(task)
    return brax_mjx.warp_model(env.sys), int(round(float(env.dt / env.sys.opt.timestep)))


def maxima(task: str, episodes: int, steps: int, seed: int = 0) -> dict:
    model, frames = model_and_frames(task)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    low, high = model.actuator_ctrlrange.T
    most_contacts = most_rows = 0
    for _ in range(episodes):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = model.qpos0 + rng.uniform(-0.1, 0.1, model.nq)
        data.qvel[:] = rng.uniform(-0.1, 0.1, model.nv)
        for _ in range(steps):
            data.ctrl[:] = rng.uniform(low, high)
            for _ in range(frames):
                mujoco.mj_step(model, data)
                most_contacts, most_rows = max(most_contacts, data.ncon), max(most_rows,
                                                                              data.nefc)
    return {"task": task, "episodes": episodes, "steps": steps, "frames": frames,
            "contacts_max": int(most_contacts), "rows_max": int(most_rows),
            "cone": "elliptic" if model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
            else "pyramidal"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=64)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    rows = []
    print("| task | contacts max | rows max | in CAPACITY |\n| --- | --- | --- | --- |")
    for task in (*BRAX, *(f"gym/{name}" for name in BRAX)):
        row = maxima(task, args.episodes, args.steps)
        rows.append(row)
        print(f"| {task} | {row['contacts_max']} | {row['rows_max']} | "
              f"{physics.CAPACITY.get(task)} |", flush=True)
    if args.out:
        meta = {"date": datetime.date.today().isoformat(), "machine": platform.machine(),
                "mujoco": mujoco.__version__, "episodes": args.episodes, "steps": args.steps}
        with open(args.out, "w") as file:
            json.dump({**meta, "rows": rows}, file, indent=2)


if __name__ == "__main__":
    main()
