"""Session 46, CPU machine: how long the evaluation program takes to lower.

`run-order [prof]`: the run's four programs lowered in its order (`programs.lowered_program`),
each time printed; with `prof`, cProfile's top of the evaluation's lowering. The other
variants lower the evaluation alone, as written (`member`: a while loop per member, vmapped)
and three other ways: `member-batched` (every loop carry batched from the start, so vmap's
while-loop rule needs no second fixpoint pass), `nested` (one loop for the whole program,
episodes and members as two vmaps of the env step) and `flat` (one loop, one vmap over
members x episodes); the env step is first lowered once under a member vmap, as the learning
program leaves its trace cache. Hopper SAC+c.t., 16 members, the 200k-run settings. Run from
the repository root: `python experiments/results/bench/commands/session46-eval-lowering.py
VARIANT [compile]`. Results: NOTES, "Next: where a cold run's wait goes"."""
import cProfile
import pstats
import sys
import time

import jax
import jax.numpy as jnp

sys.path.insert(0, "experiments")
import bench  # noqa: E402
from ctjax import envs, programs, train  # noqa: E402
from ctjax.evaluate import make_evaluate  # noqa: E402


class Args:
    steps, warmup, devices = 200_000, 5000, 0


MEMBERS = 16
cfg = bench._cfg(Args, "hopper", "sac_ct", MEMBERS)


def run_order(profiled: bool) -> None:
    trainer, sharding, params, like, _ = bench._built(cfg)
    for key in programs.in_lowering_order(bench._program_keys(cfg, cfg.eval.every)):
        profile = cProfile.Profile() if key[0] == "evaluate" and profiled else None
        started = time.perf_counter()
        if profile:
            profile.enable()
        programs.lowered_program(trainer, key, like, params, sharding)
        if profile:
            profile.disable()
            pstats.Stats(profile).sort_stats("cumulative").print_stats(30)
        print(key, "lowered", round(time.perf_counter() - started, 2))


def evaluation(variant: str):
    """The evaluation of ``variant``, lowered for MEMBERS members' agents and keys."""
    env = envs.make_env(cfg.env, cfg.physics.iterations, cfg.physics.ls_iterations,
                        cfg.physics.episode_length)
    agent = train.make_agent(cfg, env.obs_size, env.action_size)
    episodes, members = cfg.eval.episodes, MEMBERS
    keys = jax.random.split(jax.random.PRNGKey(0), members)
    agent_like = jax.eval_shape(jax.vmap(agent.init), keys)
    started = time.perf_counter()  # the env step under a member vmap, as the learning program
    jax.jit(jax.vmap(env.advance)).lower(jax.eval_shape(jax.vmap(env.reset), keys),
                                         jnp.zeros((members, env.action_size)))
    print("warm", round(time.perf_counter() - started, 2))

    def running(carry):
        _, _, done, t = carry
        return (t < env.episode_length) & ~jnp.all(done)

    def accumulated(carry, states, out):
        _, returns, done, t = carry
        return states, returns + jnp.where(done, 0.0, out.reward), done | out.ended, t + 1

    def per_member_batched(agent_state, key):
        states = jax.vmap(env.reset)(jax.random.split(key, episodes))
        zero = states.obs[:, 0] * 0  # batched under the member vmap, unlike jnp.zeros

        def advance(carry):
            actions = agent.act(agent_state, carry[0].obs)
            return accumulated(carry, *jax.vmap(env.advance)(carry[0], actions))

        init = (states, zero, zero > 1, zero.astype(jnp.int32)[0])
        return jax.lax.while_loop(running, advance, init)[1]

    def whole_program(agent_state, keys):
        split = jax.vmap(lambda key: jax.random.split(key, episodes))(keys)
        states = jax.vmap(jax.vmap(env.reset))(split)

        def advance(carry):
            states = carry[0]
            actions = jax.vmap(agent.act)(agent_state, states.obs)
            if variant == "nested":
                return accumulated(carry, *jax.vmap(jax.vmap(env.advance))(states, actions))
            flat = lambda x: x.reshape((members * episodes,) + x.shape[2:])
            stepped = jax.vmap(env.advance)(jax.tree.map(flat, states), flat(actions))
            unflat = lambda x: x.reshape((members, episodes) + x.shape[1:])
            return accumulated(carry, *jax.tree.map(unflat, stepped))

        init = (states, jnp.zeros((members, episodes)), jnp.zeros((members, episodes), bool),
                jnp.zeros((), jnp.int32))
        return jax.lax.while_loop(running, advance, init)[1]

    started = time.perf_counter()
    if variant in ("nested", "flat"):
        lowered = jax.jit(whole_program).lower(agent_like, keys)
    else:
        ev = (make_evaluate(env, agent.act, episodes) if variant == "member"
              else per_member_batched)
        lowered = jax.jit(jax.vmap(ev)).lower(agent_like, keys)
    print(variant, "lowered", round(time.perf_counter() - started, 2),
          len(lowered.as_text()) // 1000, "k")
    return lowered


if __name__ == "__main__":
    if sys.argv[1] == "run-order":
        run_order("prof" in sys.argv)
    else:
        lowered = evaluation(sys.argv[1])
        if "compile" in sys.argv:
            started = time.perf_counter()
            lowered.compile()
            print("compiled", round(time.perf_counter() - started, 2))
