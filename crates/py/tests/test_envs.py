"""teachbots.envs: Gymnasium's and PettingZoo's own checkers, determinism, rewards, render."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test, seed_test
from pettingzoo.utils.conversions import parallel_to_aec

import gymnasium as gym
import teachbots
from teachbots.envs import Follow, MultiTarget


@pytest.mark.parametrize("obs", ["state", "percept"])
def test_follow_passes_gymnasiums_env_checker(obs):
    # Registered with Gymnasium (teachbots/Follow-v0); gym.make gives it a spec, so the
    # checker also tries the render modes.
    made = gym.make("teachbots/Follow-v0", obs=obs, episode_s=30.0, render_mode="rgb_array")
    check_env(made.unwrapped, skip_render_check=False)
    check_env(Follow(obs=obs, episode_s=30.0))


def run_follow(env, seed, policy, steps=150):
    obs, info = env.reset(seed=seed)
    out = [(np.asarray(obs).tolist(), info["state"])]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(policy(info["state"]))
        out.append((np.asarray(obs).tolist(), r, term, trunc, info["time_ms"], info["state"]))
        if term or trunc:
            break
    return out


def test_follow_is_deterministic_under_reset_seed():
    rng = np.random.default_rng(0)
    acts = rng.integers(0, 4, 400).tolist()

    def replay():
        seq = iter(acts)
        return lambda state: next(seq)

    env = Follow(obs="percept")
    a = run_follow(env, 5, replay())
    env.reset()  # another trial in between changes nothing for the next seeded reset
    b = run_follow(env, 5, replay())
    assert a == b
    c = run_follow(Follow(obs="percept"), 6, replay())
    assert a != c


def test_follow_rewards_and_the_expert_beats_chance():
    env = Follow(episode_s=120.0)

    def mean_reward(policy, seed):
        state, total, n, done = env.reset(seed=seed)[1]["state"], 0.0, 0, False
        while not done:
            _, r, term, trunc, info = env.step(policy(state))
            assert r in (2.0, 1.0, -1.0)
            assert info["held_steps"] >= 1
            state, done = info["state"], term or trunc
            total, n = total + r, n + 1
        return total / n

    rng = np.random.default_rng(1)
    expert = np.mean([mean_reward(teachbots.expert_action, s) for s in (1, 2)])
    chance = np.mean([mean_reward(lambda s: int(rng.integers(4)), s) for s in (1, 2)])
    assert expert > chance + 0.3, (expert, chance)


def test_follow_render_and_percept_ranges():
    env = Follow(obs="percept", render_mode="rgb_array", render_px=200)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    # The chaser starts 25 cm behind the target (follow-training): D about 25 cm, ahead.
    assert 18 <= obs[0] <= 32 and abs(obs[1]) < 0.3 and obs[3] == 0
    for _ in range(20):
        obs, *_ = env.step(2)
        assert env.observation_space.contains(obs)
    img = env.render()
    assert img.shape[2] == 3 and max(img.shape[:2]) == 200 and img.dtype == np.uint8


def multi(**kw):
    return MultiTarget(limit_s=40.0, **kw)


@pytest.mark.parametrize("obs", ["state", "percept"])
def test_multi_target_passes_pettingzoos_parallel_api_test(obs):
    parallel_api_test(MultiTarget(obs=obs), num_cycles=1000)


def test_multi_target_passes_pettingzoos_seed_tests():
    parallel_seed_test(lambda: multi(), num_cycles=300)
    parallel_seed_test(lambda: multi(obs="percept"), num_cycles=300)
    seed_test(lambda: parallel_to_aec(multi()), num_cycles=100)


def test_multi_target_experts_capture_and_episode_ends():
    """Agents that answer each state with the expert's action capture targets, and the
    episode ends for all when every target is captured (or at the limit)."""
    env = MultiTarget(render_mode="rgb_array")
    captured_all = 0
    for seed in (1, 2, 3):
        obs, _ = env.reset(seed=seed)
        total = 0
        while env.agents:
            acts = {a: (teachbots.expert_action(int(s)) if s < 9 else 2) for a, s in obs.items()}
            obs, rew, term, trunc, info = env.step(acts)
            total += sum(i["captures"] for i in info.values())
            assert set(rew.values()) <= {2.0, 1.0, -1.0, 0.0}
        assert total == len(env.captures())
        if any(term.values()):
            assert total == 4
            captured_all += 1
        else:
            assert all(trunc.values())
    assert captured_all >= 1
    assert env.render().ndim == 3


def test_multi_target_random_placement_per_trial():
    env = multi()
    o1, _ = env.reset(seed=4)
    p1 = env._core.render(100)
    env.reset()  # the next trial: another placement
    p2 = env._core.render(100)
    env.reset(seed=4)
    p3 = env._core.render(100)
    assert not np.array_equal(p1, p2)
    assert np.array_equal(p1, p3)


def test_follow_a_step_that_loses_the_target_gets_minus_one():
    """The reward of a step in which the target leaves view is -1 (LOST_REWARD), also when
    the action had been held for some control steps before it did."""
    env = Follow(episode_s=120.0)
    rng = np.random.default_rng(0)
    lost = 0
    for seed in (1, 2, 3):
        env.reset(seed=seed)
        done = False
        while not done:
            _, r, term, trunc, info = env.step(int(rng.integers(4)))
            done = term or trunc
            if info["lost"]:
                lost += 1
                assert r == teachbots.LOST_REWARD, (seed, info)
    assert lost >= 10
