"""The compiled training program: one step is act -> env step -> buffer add -> pair sample ->
mix -> discriminator/beta update -> agent update, run as a ``lax.scan`` and vmapped over members.

The host loop (logs, progress, run directory) lives in :mod:`ctjax.runner`.

Structure instead of conditionals, since under vmap a ``lax.cond`` on a batched predicate runs
both branches: the warm-up of random actions is its own scan,
and the policy delay is an inner scan of ``policy_delay`` critic steps followed by one actor
step. Under ``train.updates=per_episode`` (the authors' schedule) a member that ends an
episode of L steps owes L updates and pays them before it steps its env again, while the
other members go on: each iteration of the chunk's loop either steps a member's env or runs
one of its updates, chosen per member; the loop is long enough for any member to take the
chunk's env steps, and a member that has taken them waits.
Evaluation is a third program, run by the host after every learning chunk on the policy
and the key the chunk ends with: kept apart, the programs (with the init program, a fourth)
compile in background threads while earlier phases run (:mod:`ctjax.programs`), and the
evaluation is compiled once for every chunk length. When no member uses continuous
transitions, the discriminator and the temperature are left out of the program altogether.
"""

from __future__ import annotations

from functools import partial
from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp
from flax import struct

from ctjax.agent import Agent
from ctjax.buffer import Buffer, Replay, Transition
from ctjax.evaluate import make_evaluate
from ctjax.members import MemberParams, uses_mixing
from ctjax.tasks import make_env, physics
from ctjax.tasks.interface import Env, EnvState, StepOutput, all_finite
from ctjax.sac import make_sac
from ctjax.settings import ProgramConfig
from ctjax.td3 import make_td3
from ctjax.transitions import Mixer, MixingState, make_mixer


@struct.dataclass
class TrainState:
    agent: Any
    mixing: MixingState
    buffer: Buffer
    env: EnvState
    key: jax.Array  # advanced by one split per stage; subkeys are used once
    step: jax.Array  # int32 env steps taken
    updates: jax.Array  # int32 critic updates made
    owed: jax.Array  # int32 updates owed for ended episodes (train.updates=per_episode)
    eval_key: jax.Array  # split off at the end of each learning chunk for its evaluation


class Trainer(NamedTuple):
    """Pure per-member functions; vmap and jit them (see :func:`compile_members`)."""

    init: Callable[[MemberParams], TrainState]
    warmup: Callable[[TrainState, MemberParams, int], tuple[TrainState, dict]]
    learn: Callable[[TrainState, MemberParams, int], tuple[TrainState, dict]]
    evaluate: Callable[[Any, jax.Array], dict]


def make_agent(cfg: ProgramConfig, obs_size: int, action_size: int) -> Agent:
    common = dict(obs_size=obs_size, action_size=action_size, hidden=cfg.train.hidden,
                  gamma=cfg.train.gamma, tau=cfg.train.tau)
    if cfg.learner == "sac":
        return make_sac(lr=cfg.sac.lr, init_alpha=cfg.sac.init_alpha, **common)
    return make_td3(lr=cfg.td3.lr, policy_delay=cfg.td3.policy_delay,
                    target_noise=cfg.td3.target_noise, noise_clip=cfg.td3.noise_clip,
                    explore_noise=cfg.td3.explore_noise, **common)


def make_envs(cfg: ProgramConfig) -> tuple[Env, Env]:
    """The task for training and for evaluation. Under JAX physics they are one env; MuJoCo
    Warp sizes its contact room by the worlds stepped together: the members while training,
    the members' evaluation episodes while evaluating."""
    members = cfg.members
    impl = physics.resolve(cfg.physics.impl, cfg.env, members=members)
    build = lambda worlds: make_env(cfg.env, cfg.physics.iterations, cfg.physics.ls_iterations,
                                    cfg.physics.episode_length, impl, worlds)
    env = build(members)
    return env, (env if impl == "jax" else build(members * cfg.eval.episodes))


def make_trainer(cfg: ProgramConfig, env: Env | None = None, eval_env: Env | None = None,
                 agent: Agent | None = None, mixer: Mixer | None = None,
                 replay: Replay = Replay()) -> Trainer:
    """The per-member programs of ``cfg``. Each part may be given instead of the one ``cfg``
    makes: ``env`` (and ``eval_env``, by default ``env``) for the task it names, ``agent``,
    ``mixer`` (:func:`ctjax.transitions.make_mixer`) and the buffer's ``replay`` functions."""
    if env is None:
        env, eval_env = make_envs(cfg)
    agent = agent or make_agent(cfg, env.obs_size, env.action_size)
    mixer = mixer or make_mixer(env.obs_size, env.action_size, cfg.train.hidden,
                                cfg.ct.disc_lr, cfg.ct.beta_lr, cfg.ct.beta_min)
    run_episodes = make_evaluate(eval_env or env, agent.act, cfg.eval.episodes)
    capacity = min(cfg.train.buffer_size, cfg.steps)
    batch_size = cfg.train.batch_size
    mixing_used = uses_mixing(cfg)

    def init(params: MemberParams) -> TrainState:
        agent_key, mixing_key, env_key, run_key = jax.random.split(
            jax.random.PRNGKey(params.seed), 4)
        return TrainState(agent=agent.init(agent_key),
                          mixing=mixer.init(mixing_key, params.mixing),
                          buffer=replay.init(capacity, env.obs_size, env.action_size),
                          env=env.reset(env_key), key=run_key, step=jnp.zeros((), jnp.int32),
                          updates=jnp.zeros((), jnp.int32), owed=jnp.zeros((), jnp.int32),
                          eval_key=jnp.zeros_like(run_key))

    def interact(state: TrainState, action: jax.Array, key: jax.Array,
                 stepping: jax.Array | bool = True):
        """One env step and its transition stored; where ``stepping`` is False (a member
        paying owed updates) the env, the buffer and the step count stay as they were."""
        env_state, out = env.step(state.env, action, key)
        transition = Transition(obs=state.env.obs, action=action, reward=out.reward,
                                next_obs=out.next_obs,
                                terminated=out.terminated.astype(jnp.float32))
        buffer = replay.add(state.buffer, transition, out.ended, out.finite, stepping)
        state = state.replace(env=_where(stepping, env_state, state.env), buffer=buffer,
                              step=state.step + jnp.asarray(stepping, jnp.int32))
        episode = _episode_metrics(out)
        return state, {k: jnp.where(stepping, v, 0) for k, v in episode.items()}

    def warmup_step(state: TrainState, _):
        key, action_key, reset_key = jax.random.split(state.key, 3)
        action = jax.random.uniform(action_key, (env.action_size,), minval=-1.0, maxval=1.0)
        return interact(state.replace(key=key), action, reset_key)

    def train_critic(params: MemberParams, state: TrainState, sample_key, mix_key, critic_key):
        """Pairs from the buffer, mixed where the member uses c.t., one discriminator and
        beta step, and one critic step: ``(state, batch, metrics)``."""
        first, second, first_ended = replay.sample_pairs(
            state.buffer, sample_key, batch_size, params.mixing.random_pairs)
        mixing, batch, mix_metrics = state.mixing, first, {}
        if mixing_used:  # static: a program of plain SAC/TD3 members has no discriminator
            mixing, batch, mix_metrics = mixer.update(state.mixing, first, second, first_ended,
                                                      params.mixing, mix_key)
        agent_state, critic_metrics = agent.update_critic(state.agent, batch, critic_key)
        return (state.replace(agent=agent_state, mixing=mixing), batch,
                {**mix_metrics, **critic_metrics})

    def critic_step(params: MemberParams, state: TrainState, _):
        key, action_key, reset_key, sample_key, mix_key, critic_key = jax.random.split(
            state.key, 6)
        action = agent.explore(state.agent, state.env.obs, action_key)
        state, episode_metrics = interact(state.replace(key=key), action, reset_key)
        state, batch, metrics = train_critic(params, state, sample_key, mix_key, critic_key)
        return state, (batch, {**episode_metrics, **metrics})

    def learn_step(params: MemberParams, state: TrainState, _):
        state, (batches, metrics) = jax.lax.scan(
            partial(critic_step, params), state, length=agent.policy_delay)
        key, actor_key = jax.random.split(state.key)
        last_batch = jax.tree.map(lambda x: x[-1], batches)
        agent_state, actor_metrics = agent.update_actor(state.agent, last_batch, actor_key)
        metrics = {**jax.tree.map(jnp.mean, metrics), **actor_metrics,
                   "episodes": metrics["episodes"].sum(),
                   "return_sum": metrics["return_sum"].sum()}
        return state.replace(agent=agent_state, key=key,
                             updates=state.updates + agent.policy_delay), metrics

    def warmup(state: TrainState, params: MemberParams, length: int):
        del params
        state, metrics = jax.lax.scan(warmup_step, state, length=length)
        return state, _summarise(metrics, state)

    def learn_per_step(state: TrainState, params: MemberParams, length: int):
        """``length`` env steps of learning, one update after each (a multiple of the policy
        delay)."""
        started = state.updates
        state, metrics = jax.lax.scan(partial(learn_step, params), state,
                                      length=length // agent.policy_delay)
        key, eval_key = jax.random.split(state.key)
        summary = {**_summarise(metrics, state), "updates": state.updates - started}
        return state.replace(key=key, eval_key=eval_key), summary

    def update(params: MemberParams, state: TrainState, key: jax.Array):
        """One critic update from the buffer, and the actor's where the policy delay has come
        round: ``(state, critic and c.t. metrics, actor metrics, whether the actor moved)``."""
        sample_key, mix_key, critic_key, actor_key = jax.random.split(key, 4)
        state, batch, metrics = train_critic(params, state, sample_key, mix_key, critic_key)
        actor_moved, actor_metrics = agent.update_actor(state.agent, batch, actor_key)
        due = (state.updates + 1) % agent.policy_delay == 0
        agent_state = _where(due, actor_moved, state.agent)
        return (state.replace(agent=agent_state, updates=state.updates + 1), metrics,
                actor_metrics, due)

    def learn_per_episode(state: TrainState, params: MemberParams, length: int):
        """Until the member has taken ``length`` more env steps: an update while it owes any,
        else an env step; an episode of L steps that ends adds L owed updates. Updates still
        owed when the chunk's steps are taken carry over to the next chunk.

        What a member owes at the start and the steps of its episode then under way add up
        to at most one episode, so ``2 * length + episode_length`` iterations always suffice:
        the loop is a scan of that many, in which a member that has taken its steps does
        nothing. (A while loop that members leave at different iterations would, under vmap,
        select the whole state, replay buffer included, at every iteration.)"""
        target = state.step + length
        _, like, actor_like, _ = jax.eval_shape(partial(update, params), state, state.key)
        zeros = lambda tree: jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), tree)
        started = state.updates

        def body(carry, _):
            state, sums, actor_sums, counts = carry
            active = state.step < target
            paying = active & (state.owed > 0)
            stepping = active & ~paying
            key, action_key, reset_key, update_key = jax.random.split(state.key, 4)
            action = agent.explore(state.agent, state.env.obs, action_key)
            stepped, episode = interact(state, action, reset_key, stepping)
            # A paying member's buffer and env are unchanged in ``stepped``.
            updated, metrics, actor_metrics, due = update(params, stepped, update_key)
            owed = jnp.where(episode["episodes"] > 0, state.env.t + 1, state.owed)
            state = stepped.replace(
                agent=_where(paying, updated.agent, state.agent),
                mixing=_where(paying, updated.mixing, state.mixing),
                updates=jnp.where(paying, updated.updates, state.updates),
                owed=jnp.where(paying, state.owed - 1, owed),
                key=jnp.where(active, key, state.key))
            add = lambda mask: lambda total, x: total + jnp.where(mask, x, 0)
            sums = jax.tree.map(add(paying), sums, metrics)
            actor_sums = jax.tree.map(add(paying & due), actor_sums, actor_metrics)
            counts = {"updates": counts["updates"] + paying,
                      "actor_updates": counts["actor_updates"] + (paying & due),
                      "episodes": counts["episodes"] + episode["episodes"],
                      "return_sum": counts["return_sum"] + episode["return_sum"]}
            return (state, sums, actor_sums, counts), None

        counts = {"updates": jnp.zeros((), jnp.int32), "actor_updates": jnp.zeros((), jnp.int32),
                  "episodes": jnp.zeros((), jnp.int32), "return_sum": jnp.zeros(())}
        (state, sums, actor_sums, counts), _ = jax.lax.scan(
            body, (state, zeros(like), zeros(actor_like), counts),
            length=2 * length + env.episode_length)
        mean = lambda total, n: jax.tree.map(
            lambda x: jnp.where(n > 0, x / jnp.maximum(n, 1), jnp.nan), total)
        summary = {**mean(sums, counts["updates"]), **mean(actor_sums, counts["actor_updates"]),
                   **_chunk_end(counts["episodes"], counts["return_sum"], state),
                   "updates": state.updates - started}
        key, eval_key = jax.random.split(state.key)
        return state.replace(key=key, eval_key=eval_key), summary

    learn = learn_per_episode if cfg.train.updates == "per_episode" else learn_per_step

    def evaluate(agent_state: Any, eval_key: jax.Array) -> dict:
        """``eval.episodes`` deterministic episodes of the policy in ``agent_state`` (a
        chunk's ``state.agent``, with its ``state.eval_key``): ``eval_returns`` [episodes], and
        ``eval_overflow``, the evaluation's steps whose physics overflowed.
        It reads no other part of the state, so that the run may evaluate a copy of the
        policy while the next chunk, which donates the state, runs."""
        returns, overflow = run_episodes(agent_state, eval_key)
        return {"eval_returns": returns, "eval_overflow": overflow}

    return Trainer(init=init, warmup=warmup, learn=learn, evaluate=evaluate)


def diverged(state: TrainState) -> jax.Array:
    """Whether any parameter of the agent or the discriminator is non-finite (one member)."""
    return ~all_finite(state.agent, state.mixing)


def _where(mask: jax.Array | bool, new: Any, old: Any) -> Any:
    """``new`` where ``mask``, else ``old``, leaf by leaf."""
    return jax.tree.map(lambda n, o: jnp.where(mask, n, o), new, old)


def _episode_metrics(out: StepOutput) -> dict:
    return {"episodes": out.ended.astype(jnp.int32), "return_sum": out.episode_return}


def _summarise(metrics: dict, state: TrainState) -> dict:
    """Chunk means of the step metrics, episode counts summed, and running env counters."""
    summary = {k: jnp.mean(v) for k, v in metrics.items() if k not in ("episodes", "return_sum")}
    return {**summary, **_chunk_end(metrics["episodes"].sum(), metrics["return_sum"].sum(),
                                    state)}


def _chunk_end(episodes: jax.Array, return_sum: jax.Array, state: TrainState) -> dict:
    """A chunk's ended episodes and their mean return, and the running counters at its end."""
    return {"episodes": episodes,
            "train_return": jnp.where(episodes > 0, return_sum / jnp.maximum(episodes, 1),
                                      jnp.nan),
            "nonfinite": state.env.nonfinite, "overflow": state.env.overflow,
            "diverged": diverged(state), "step": state.step}


def compile_members(fn: Callable, length: int | None = None,
                    sharding: jax.sharding.Sharding | None = None) -> Callable:
    """``jit(vmap(fn))`` over the leading member axis of (state, params); donates the state.
    With ``sharding`` (see :mod:`ctjax.devices`) every input and output is split by member."""
    body = fn if length is None else partial(fn, length=length)
    if sharding is None:
        return jax.jit(jax.vmap(body), donate_argnums=0)
    return jax.jit(jax.vmap(body), donate_argnums=0, in_shardings=(sharding, sharding),
                   out_shardings=sharding)

