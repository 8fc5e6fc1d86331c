"""Ring buffer: valid first indices, successors across the wrap-around, end flags, uniformity."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from ctjax import buffer as replay
from ctjax.buffer import Transition


def _transition(step_id: int) -> Transition:
    """A transition whose every field encodes the step it came from."""
    value = jnp.float32(step_id)
    return Transition(obs=jnp.full((2,), value), action=jnp.full((1,), value), reward=value,
                      next_obs=jnp.full((2,), value + 0.5), terminated=jnp.float32(0.0))


def _filled(capacity: int, count: int, ends=()) -> replay.Buffer:
    buffer = replay.init(capacity, obs_size=2, action_size=1)
    for step_id in range(count):
        buffer = replay.add(buffer, _transition(step_id), jnp.array(step_id in ends),
                            jnp.array(True))
    return buffer


def _ids(transitions: Transition) -> np.ndarray:
    return np.asarray(transitions.reward).astype(int)


def test_never_samples_the_newest_slot_before_wrapping():
    buffer = _filled(capacity=8, count=5)
    first, second, _ = replay.sample_pairs(buffer, jax.random.PRNGKey(0), 4000)
    assert set(_ids(first)) == {0, 1, 2, 3}
    np.testing.assert_array_equal(_ids(second), _ids(first) + 1)


def test_successor_is_next_step_across_the_wrap_around():
    buffer = _filled(capacity=8, count=13)  # slots hold steps 8..12 then 5..7
    first, second, _ = replay.sample_pairs(buffer, jax.random.PRNGKey(1), 4000)
    assert set(_ids(first)) == set(range(5, 12))  # the oldest kept step to the one before newest
    np.testing.assert_array_equal(_ids(second), _ids(first) + 1)
    np.testing.assert_array_equal(np.asarray(first.next_obs[:, 0]), _ids(first) + 0.5)


def test_episode_end_flag_marks_the_first_transition_of_the_pair():
    ends = {6, 9}
    buffer = _filled(capacity=8, count=13, ends=ends)
    first, _, ended = replay.sample_pairs(buffer, jax.random.PRNGKey(2), 4000)
    np.testing.assert_array_equal(np.asarray(ended), np.isin(_ids(first), list(ends)))


def test_first_index_is_uniform_over_valid_slots():
    buffer = _filled(capacity=16, count=27)  # wrapped: 15 valid first slots
    first, _, _ = replay.sample_pairs(buffer, jax.random.PRNGKey(3), 60_000)
    counts = np.bincount(_ids(first) - 11, minlength=15)
    assert counts.shape == (15,)
    assert stats.chisquare(counts).pvalue > 1e-3


def test_dropped_step_writes_nothing_and_ends_the_previous_episode():
    buffer = _filled(capacity=8, count=3)
    dropped = replay.add(buffer, _transition(99), jnp.array(False), jnp.array(False))
    assert int(dropped.size) == 3 and int(dropped.position) == 3
    assert 99 not in np.asarray(dropped.data.reward)
    np.testing.assert_array_equal(np.asarray(dropped.ended[:3]), [False, False, True])


@pytest.mark.parametrize("valid", [True, False])
def test_a_member_that_does_not_step_leaves_the_buffer_as_it_was(valid):
    buffer = _filled(capacity=8, count=3)
    kept = replay.add(buffer, _transition(99), jnp.array(True), jnp.array(valid),
                      jnp.array(False))
    for before, after in zip(jax.tree.leaves(buffer), jax.tree.leaves(kept)):
        np.testing.assert_array_equal(np.asarray(after), np.asarray(before))


def test_random_pairs_draw_the_second_from_the_whole_buffer():
    buffer = _filled(capacity=8, count=5)
    first, second, _ = replay.sample_pairs(buffer, jax.random.PRNGKey(4), 4000, True)
    assert set(_ids(second)) == {0, 1, 2, 3, 4}
    assert np.mean(_ids(second) == _ids(first) + 1) < 0.5


@pytest.mark.parametrize("count", [2, 8, 9])
def test_sampled_pairs_stay_inside_written_slots(count):
    buffer = _filled(capacity=8, count=count)
    first, second, _ = replay.sample_pairs(buffer, jax.random.PRNGKey(5), 500)
    assert _ids(first).min() >= max(0, count - 8) and _ids(second).max() <= count - 1
