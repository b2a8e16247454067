"""Gymnasium and PettingZoo environments on the teachbots simulator.

* :class:`Follow` (Gymnasium, id ``teachbots/Follow-v0``): one chaser learns to follow the
  training target of ``follow-training`` (the paper's special training environment).
* :class:`MultiTarget` (PettingZoo ``ParallelEnv``): the four chasers of ``multi-target`` are
  the agents; the four targets run their own brains.

How an action acts: whenever a chaser's brain has just decided to follow (an uncaptured
target in view), the action's wheel command (the brain's own turn and forward speeds)
replaces the brain's own choice for the next control step; with no target in view the
brain's avoidance drives. The brain still perceives (its Schmitt triggers make the follow
state), lights its lights and captures. Actions: 0 turn right, 1 turn left, 2 forward, 3 stop.

Observations (``obs=``): ``"state"``, the follow state as a ``Discrete`` (row
``3·(P_θ+1) + (P_d+1)``; ``MultiTarget`` adds 9 = no target in view), or ``"percept"``, a
``Box`` of what the brain perceives: ``D`` (cm, the integer locator), ``cos φ``, the two
levels ``P_θ`` and ``P_d`` (−1, 0, 1), and the four distance sensors (ADC 0..255);
``MultiTarget`` puts "target in view" first and "holds a captive" last.

Both are deterministic under ``reset(seed=…)``: the seed is the scenario's seed; a reset
without a seed starts the next trial of the same seed. ``render()`` (``render_mode=
"rgb_array"``) returns the arena with the robots' trails as an ``(H, W, 3)`` uint8 array.
"""

from __future__ import annotations

import numpy as np

from . import _core

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - the extra is missing
    raise ImportError(
        "teachbots.envs needs Gymnasium and PettingZoo: pip install 'teachbots[envs]'"
    ) from e

__all__ = ["Follow", "MultiTarget"]

_MAX_SEED = 2**63


def _percept_space(n_extra_front: int, n_extra_back: int) -> spaces.Box:
    low = [0.0] * n_extra_front + [0.0, -1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0] + [0.0] * n_extra_back
    high = [1.0] * n_extra_front + [255.0, 1.0, 1.0, 1.0, 255.0, 255.0, 255.0, 255.0] + [1.0] * n_extra_back
    return spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)


def _check_modes(obs: str, render_mode: str | None) -> None:
    if obs not in ("state", "percept"):
        raise ValueError(f"obs must be 'state' or 'percept', not {obs!r}")
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")


class Follow(gym.Env):
    """One chaser learns to follow (Gymnasium).

    One step is one *segment*, as the brain learns: the action is held until the follow
    state changes or the scenario's ``hold_steps`` control steps (1 s) have passed. The
    reward is the paper's state-weight reward of the state reached: 2 in the goal state, 1
    with one error, −1 with two. A step in which the target leaves view gets −1 (then the
    brain's avoidance drives until it is seen again); a relocation of the training target
    ends the step with the reward of the state held until the jump (``info["relocated"]``).
    Episodes are truncated after ``episode_s`` simulated seconds (never terminated).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        obs: str = "state",
        scenario: str = "follow-training",
        training: bool = True,
        episode_s: float = 120.0,
        render_mode: str | None = None,
        render_px: int = 480,
    ):
        _check_modes(obs, render_mode)
        self._core = _core.FollowCore(scenario, training, episode_s)
        self._obs_kind = obs
        self.action_space = spaces.Discrete(4)
        if obs == "state":
            self.observation_space = spaces.Discrete(9)
        else:
            self.observation_space = _percept_space(0, 0)
        self.render_mode = render_mode
        self._render_px = render_px
        self._seeded = False

    def _obs(self, state, percept):
        return np.int64(state) if self._obs_kind == "state" else percept

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(_MAX_SEED))
        if seed is not None:
            self._seeded = True
        state, percept, info = self._core.reset(seed)
        info["state"] = int(state)
        return self._obs(state, percept), info

    def step(self, action):
        state, percept, reward, truncated, info = self._core.step(int(action))
        info["state"] = int(state)
        return self._obs(state, percept), float(reward), False, bool(truncated), info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._core.render(self._render_px)
        return None

    @property
    def lights(self) -> int:
        """The chaser's light bits now (:class:`teachbots.Lights`)."""
        return self._core.lights


try:
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover - the extra is missing
    raise ImportError(
        "teachbots.envs needs Gymnasium and PettingZoo: pip install 'teachbots[envs]'"
    ) from e


class MultiTarget(ParallelEnv):
    """The paper's multi-target tracking, 4 v 4 (PettingZoo ``ParallelEnv``).

    Agents ``chaser_<ID>``; one step is ``decision_steps`` control steps (32 ms each) with
    every action held. Each chaser's reward is the state-weight reward of its follow state at
    the end of the step, 0 with no target in view. The episode terminates for all when every
    target is captured (a chaser captures by holding the goal state for the scenario's
    ``capture_hold_ms``) and is truncated at ``limit_s`` (E4's 300 s); ``info["captures"]``
    counts a chaser's captures in the step.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "name": "teachbots_multi_target_v0",
        "is_parallelizable": True,
        "render_fps": 8,
    }

    def __init__(
        self,
        obs: str = "state",
        scenario: str = "multi-target",
        decision_steps: int = 4,
        limit_s: float = 300.0,
        render_mode: str | None = None,
        render_px: int = 480,
    ):
        _check_modes(obs, render_mode)
        self._core = _core.MultiCore(scenario, decision_steps, limit_s)
        self._obs_kind = obs
        self.possible_agents = [f"chaser_{i}" for i in self._core.chaser_ids]
        self.agents = []
        self.render_mode = render_mode
        self._render_px = render_px
        self._seeded = False
        if obs == "state":
            self._obs_spaces = {a: spaces.Discrete(10) for a in self.possible_agents}
        else:
            self._obs_spaces = {a: _percept_space(1, 1) for a in self.possible_agents}
        self._act_spaces = {a: spaces.Discrete(4) for a in self.possible_agents}

    # One space object per agent (PettingZoo seeds them and checks they are the same).
    def observation_space(self, agent):
        return self._obs_spaces[agent]

    def action_space(self, agent):
        return self._act_spaces[agent]

    def _obs(self, states, percepts):
        if self._obs_kind == "state":
            return {a: np.int64(states[k]) for k, a in enumerate(self.possible_agents)}
        return {a: percepts[k] for k, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None and not self._seeded:
            seed = int(np.random.SeedSequence().entropy % _MAX_SEED)
        if seed is not None:
            self._seeded = True
        states, percepts, info = self._core.reset(seed)
        self.agents = list(self.possible_agents)
        obs = self._obs(states, percepts)
        infos = {a: {"time_ms": info["time_ms"]} for a in self.agents}
        return obs, infos

    def step(self, actions):
        if not self.agents:
            return {}, {}, {}, {}, {}
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {', '.join(missing)}")
        acts = [int(actions[a]) for a in self.possible_agents]
        states, percepts, rewards, terminated, truncated, info = self._core.step(acts)
        agents = self.agents
        obs = self._obs(states, percepts)
        rew = {a: float(rewards[k]) for k, a in enumerate(agents)}
        terms = {a: bool(terminated) for a in agents}
        truncs = {a: bool(truncated) for a in agents}
        infos = {
            a: {"captures": int(info["captures"][k]), "time_ms": info["time_ms"]}
            for k, a in enumerate(agents)
        }
        if terminated or truncated:
            self.agents = []
        return obs, rew, terms, truncs, infos

    def captures(self):
        """The captures of this episode: ``(time_ms, chaser ID, target ID)`` each."""
        return self._core.captures()

    def render(self):
        if self.render_mode == "rgb_array":
            return self._core.render(self._render_px)
        return None

    def close(self):
        pass


gym.register(id="teachbots/Follow-v0", entry_point="teachbots.envs:Follow")
