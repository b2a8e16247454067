"""Learning to follow in teachbots' Follow env: a float tabular Q-learner (epsilon-greedy 0.1,
alpha 0.2, gamma 0.8) beside the brain's own compact Q-learning (u8 table, roulette wheel, a
step bonus in place of gamma), 3 seeds each; the expert's policy for reference.
Usage: python examples/python/follow_learners.py [EPISODES] [OUT.png]"""
import sys

import matplotlib.pyplot as plt
import numpy as np

import teachbots
from teachbots.envs import Follow

EPISODES = int(sys.argv[1]) if len(sys.argv) > 1 else 30
OUT = sys.argv[2] if len(sys.argv) > 2 else "follow_learners.png"
EXPERT = [teachbots.expert_action(s) for s in range(9)]


def float_q(seed):
    rng, q = np.random.default_rng(seed), np.zeros((9, 4))
    def learn(s, a, r, s2):
        q[s, a] += 0.2 * (r + 0.8 * q[s2].max() - q[s, a])
    act = lambda s: int(rng.integers(4)) if rng.random() < 0.1 else int(np.argmax(q[s]))  # noqa
    return act, learn, lambda: np.argmax(q, axis=1)


def compact_q(seed):  # the firmware's QTable code: update, roulette wheel, greedy
    agent = teachbots.CompactQ(seed=seed, gain=1, rule="compact")
    greedy = lambda: [agent.act(s, explore=False) for s in range(9)]  # noqa
    return agent.act, lambda s, a, r, s2: agent.learn(s, a, int(r), s2), greedy


def expert(seed):
    return (lambda s: EXPERT[s]), (lambda *t: None), (lambda: EXPERT)


def curves(make, seeds=(1, 2, 3)):
    reward, like = np.zeros((len(seeds), EPISODES)), np.zeros((len(seeds), EPISODES))
    for i, seed in enumerate(seeds):
        env, (act, learn, greedy) = Follow(episode_s=60.0), make(seed)
        s, _ = env.reset(seed=seed)  # then each reset() is the next trial of this seed
        for ep in range(EPISODES):
            total, n, done = 0.0, 0, False
            while not done:
                a = act(int(s))
                s2, r, term, trunc, _ = env.step(a)
                learn(int(s), a, r, int(s2))
                s, done, total, n = s2, term or trunc, total + r, n + 1
            reward[i, ep], like[i, ep] = total / n, np.sum(np.asarray(greedy()) == EXPERT)
            s, _ = env.reset()
    return reward.mean(0), like.mean(0)


fig, axes = plt.subplots(1, 2, figsize=(10, 4))
LEARNERS = (("float Q-learning", float_q), ("brain's compact Q", compact_q), ("expert", expert))
for name, make in LEARNERS:
    r, e = curves(make)
    for ax, y in zip(axes, (r, e)):
        ax.plot(np.arange(1, EPISODES + 1), y, "--" if name == "expert" else "-", label=name)
    print(f"{name}: reward per step, last 5 episodes {r[-5:].mean():.2f}; like expert {e[-1]:.1f}/9")
axes[0].set(xlabel="episode (60 s)", ylabel="mean reward per step", title="Follow: reward")
axes[1].set(xlabel="episode (60 s)", ylabel="states of 9", title="greedy = expert's", ylim=(0, 9.5))
[ax.legend() for ax in axes], fig.tight_layout(), fig.savefig(OUT, dpi=100), print(f"wrote {OUT}")
