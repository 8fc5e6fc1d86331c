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
import sys, time
import jax, jax.numpy as jnp
from ctjax import config, train, envs
from ctjax.evaluate import make_evaluate
variant = sys.argv[1]
if variant == "run-order":
    import cProfile, pstats
    sys.path.insert(0, "experiments")
    import bench
    from ctjax import programs

    class Args:
        steps, warmup, devices = 200_000, 5000, 0

    cfg = bench._cfg(Args, "hopper", "sac_ct", 16)
    trainer, sharding, params, like, build_s = bench._built(cfg)
    for key in programs.in_lowering_order(bench._program_keys(cfg, cfg.eval.every)):
        profile = cProfile.Profile() if key[0] == "evaluate" and "prof" in sys.argv else None
        t = time.perf_counter()
        if profile:
            profile.enable()
        programs.lowered_program(trainer, key, like, params, sharding)
        if profile:
            profile.disable()
            pstats.Stats(profile).sort_stats("cumulative").print_stats(30)
        print(key, "lowered", round(time.perf_counter() - t, 2))
    raise SystemExit
cfg = config.parse(["env=hopper", "algo=sac_ct", "seeds=16", "steps=200000", "train.warmup=5000", "out=x"])
env = envs.make_env(cfg.env, cfg.physics.iterations, cfg.physics.ls_iterations, cfg.physics.episode_length)
agent = train.make_agent(cfg, env.obs_size, env.action_size)
E, M = cfg.eval.episodes, 16
agent_like = jax.eval_shape(jax.vmap(agent.init), jax.random.split(jax.random.PRNGKey(0), M))
keys = jax.random.split(jax.random.PRNGKey(0), M)
# warm the trace caches as the learning program would: advance per member under vmap
t = time.perf_counter()
jax.jit(jax.vmap(lambda s, a: env.advance(s, a))).lower(
    jax.eval_shape(jax.vmap(env.reset), keys), jnp.zeros((M, env.action_size)))
print("warm", round(time.perf_counter() - t, 2))
t = time.perf_counter()
if variant in ("member", "member-batched"):
    if variant == "member":
        ev = make_evaluate(env, agent.act, E)
    else:
        def ev(agent_state, key):
            states = jax.vmap(env.reset)(jax.random.split(key, E))
            zero = states.obs[:, 0] * 0
            def running(c):
                _, _, done, t = c
                return (t < env.episode_length) & ~jnp.all(done)
            def advance(c):
                states, returns, done, t = c
                states, out = jax.vmap(env.advance)(states, agent.act(agent_state, states.obs))
                return states, returns + jnp.where(done, 0.0, out.reward), done | out.ended, t + 1
            init = (states, zero, zero > 1, zero.astype(jnp.int32)[0])
            return jax.lax.while_loop(running, advance, init)[1]
    lowered = jax.jit(jax.vmap(ev)).lower(agent_like, keys)
else:
    def ev(agent_state, keys):
        states = jax.vmap(jax.vmap(env.reset))(jax.vmap(lambda k: jax.random.split(k, E))(keys))
        def running(c):
            _, _, done, t = c
            return (t < env.episode_length) & ~jnp.all(done)
        def advance(c):
            states, returns, done, t = c
            actions = jax.vmap(agent.act)(agent_state, states.obs)
            if variant == "flat":
                flat = lambda x: x.reshape((M * E,) + x.shape[2:])
                s2, out = jax.vmap(env.advance)(jax.tree.map(flat, states), flat(actions))
                states, out = jax.tree.map(lambda x: x.reshape((M, E) + x.shape[1:]), (s2, out))
            else:
                states, out = jax.vmap(jax.vmap(env.advance))(states, actions)
            return states, returns + jnp.where(done, 0.0, out.reward), done | out.ended, t + 1
        init = (states, jnp.zeros((M, E)), jnp.zeros((M, E), bool), jnp.zeros((), jnp.int32))
        return jax.lax.while_loop(running, advance, init)[1]
    lowered = jax.jit(ev).lower(agent_like, keys)
print(variant, "lowered", round(time.perf_counter() - t, 2), len(lowered.as_text()) // 1000, "k")
if "compile" in sys.argv:
    t = time.perf_counter(); lowered.compile(); print("compiled", round(time.perf_counter() - t, 2))
