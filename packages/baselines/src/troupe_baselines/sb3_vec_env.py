"""A Stable-Baselines3 ``VecEnv`` over a multi-agent env: every agent of every copy is one SB3 env slot.

One SB3 policy then acts for every agent (parameter sharing, as IPPO with
shared weights), and SB3's PPO, A2C, DQN, sb3-contrib's ``MaskablePPO`` and
SB3's logger, callbacks and ``evaluate_policy`` work unchanged::

    import troupe_envs
    from sb3_contrib import MaskablePPO
    from troupe_baselines.sb3_vec_env import SB3VecEnv

    env = SB3VecEnv(troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 8, seed=0))  # 8 copies x 2 agents = 16 slots
    MaskablePPO("MlpPolicy", env, seed=0).learn(100_000)

Slot ``e * n_agents + j`` is agent ``j`` of copy ``e``.  The env is a
vector env that steps its copies as arrays (``troupe_envs.make_vec``, the
supported and fast path, or a user's own with that interface: see
``common/array_adapter.py``), or a list of factories of PettingZoo
``ParallelEnv`` copies (stepped one after the other; a single env counts as
one copy).  Both reach the slots through troupe-baselines' own adapters
(``common/env_adapter.py``), so observations are flattened and zero-padded to
the largest agent and actions padded to the largest ``Discrete`` space, the
padding masked out, as the baselines see them.

* **Observations**: ``[num_envs, obs_dim]`` float32, plus a one-hot agent id
  where ``agent_id`` is on (by default where agents' spaces differ, as MPE's
  speaker-listener, adversary and predator-prey, so that one policy can tell
  the roles apart).
* **Masks**: :meth:`action_masks` ``[num_envs, n_actions]`` bool, which
  ``MaskablePPO`` reads through ``env_method("action_masks")``.  Policies that
  ignore masks may pick a masked action: ``masked_actions="env"`` hands it to
  the env (LBF, RWARE and MPE play a move the rules forbid as a no-op;
  SMAC-lite refuses a masked action unless made with
  ``unavailable_actions="stop"``; an action beyond an agent's own space, e.g.
  speaker-listener's speaker, raises ``ValueError``); ``"first_legal"`` plays
  the agent's first legal action instead.
* **Rewards** (``reward``): ``"own"`` (default) gives each slot its agent's
  reward, ``"team"`` the sum of its copy's agents' rewards (the paper's
  common reward).  ``"own"`` is the default because it is right for every
  task: where the env already hands each agent the team reward (SMAC-lite,
  the matrix games, MPE spread) it *is* the team reward, on the competitive
  MPE tasks (adversary, predator-prey, both teams learning) a sum over
  opposing teams would mean nothing, and on LBF each agent's share of the
  food it helped load is what independent learners were evaluated with.
* **Episode ends** as SB3's ``DummyVecEnv``: a copy's episode ends for all its
  slots at once (``dones``); the observation returned is already the next
  episode's first, the last one is ``infos[i]["terminal_observation"]`` and
  ``infos[i]["TimeLimit.truncated"]`` marks a time-out, from which PPO
  bootstraps.  Each ended slot reports SB3 ``Monitor``'s
  ``infos[i]["episode"]`` (``r``, ``l``, ``t``; so the logger shows
  ``ep_rew_mean`` and ``evaluate_policy`` counts episodes without a
  ``Monitor``) and, where the env reports wins (SMAC-lite),
  ``infos[i]["is_success"]`` (the logger's ``success_rate``).
* **Seeding**: ``seed(s)`` makes the next reset seed copy ``e`` with
  ``s + e`` (the vector env's convention: copy ``e`` plays the single env's
  episodes from ``reset(seed=s + e)``); SB3 models call it with their
  ``seed``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

from troupe_baselines.common.env_adapter import VectorAdapter, adapt

_PER_SLOT_METHODS = ("action_masks",)  # answered for each slot from this VecEnv's rows, not by the env behind it


class SB3VecEnv(VecEnv):
    """``env``'s agents of every copy as the slots of one SB3 ``VecEnv`` (see the module doc).

    ``agent_id``: append a one-hot agent id to each observation (``None``:
    where the agents' observation or action spaces differ).  ``reward``:
    ``"own"`` or ``"team"``.  ``masked_actions``: ``"env"`` or
    ``"first_legal"``.  ``episode_limit``: the time limit, where the env
    does not say (``max_cycles``).
    """

    def __init__(
        self,
        env: Any | Sequence[Callable[[], Any]],
        *,
        agent_id: bool | None = None,
        reward: Literal["own", "team"] = "own",
        masked_actions: Literal["env", "first_legal"] = "env",
        episode_limit: int | None = None,
    ) -> None:
        if reward not in ("own", "team"):
            raise ValueError(f"reward must be 'own' (each agent's) or 'team' (the sum of a copy's), got {reward!r}")
        if masked_actions not in ("env", "first_legal"):
            raise ValueError(f"masked_actions must be 'env' or 'first_legal', got {masked_actions!r}")
        self._adapter: VectorAdapter = adapt(env, episode_limit, n_envs=1, with_state=False, training=True)
        a = self._adapter
        self.n_copies, self.n_agents, self.possible_agents = a.n_envs, a.n_agents, list(a.agents)
        self.agent_id = _agents_differ(a) if agent_id is None else bool(agent_id)
        self.reward, self.masked_actions = reward, masked_actions
        width = a.obs_dim + (a.n_agents if self.agent_id else 0)
        observation_space = spaces.Box(-np.inf, np.inf, (width,), np.float32)
        super().__init__(a.n_envs * a.n_agents, observation_space, spaces.Discrete(a.n_actions))
        self._ids = np.broadcast_to(np.eye(a.n_agents, dtype=np.float32), (a.n_envs, a.n_agents, a.n_agents))
        self._started = False
        self._avail = np.ones((a.n_envs, a.n_agents, a.n_actions), bool)
        self._returns = np.zeros((a.n_envs, a.n_agents))
        self._lengths = np.zeros(a.n_envs, np.int64)
        self._actions: np.ndarray | None = None
        self._copy_seed: int | None = None
        self._t0 = time.time()

    # ----------------------------------------------------------- SB3 API
    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seed the next :meth:`reset`: copy ``e`` gets ``seed + e`` (``None``: a random ``seed``); the seed of
        each slot's copy."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._copy_seed = int(seed)
        return [self._copy_seed + i // self.n_agents for i in range(self.num_envs)]

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        if options:
            raise ValueError("SB3VecEnv: the env takes no reset options; give its parameters to make_vec/make")

    def reset(self) -> np.ndarray:
        seeds = None if self._copy_seed is None else [self._copy_seed + e for e in range(self.n_copies)]
        self._copy_seed = None
        obs, _, avail = self._adapter.reset(seeds)
        self._avail = avail
        self._returns[:] = 0
        self._lengths[:] = 0
        self._started = True
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._slots(obs)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if not self._started or self._actions is None:
            raise RuntimeError("SB3VecEnv: step() called before reset()")
        actions, masked = self._joint_actions(self._actions)
        self._actions = None
        try:
            t = self._adapter.step(actions)
        except ValueError as err:
            if not masked:
                raise
            raise ValueError(
                f"{err}. A policy that ignores masks (SB3's PPO) picked it: train sb3_contrib's MaskablePPO "
                "(it reads action_masks()), or make the SB3VecEnv with masked_actions='first_legal'"
            ) from err
        reward = t.reward.sum(axis=1, keepdims=True).repeat(self.n_agents, 1) if self.reward == "team" else t.reward
        self._returns += reward
        self._lengths += 1
        ended = t.terminated | t.truncated
        obs, avail = t.obs, t.avail
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if ended.any():
            copies = np.flatnonzero(ended)
            obs, avail = obs.copy(), avail.copy()
            obs[copies], _, avail[copies] = self._adapter.reset(copies=copies)
            self._episode_infos(infos, copies, self._slots(t.obs, copies), t)
        self._avail = avail
        dones = np.repeat(ended, self.n_agents)
        return self._slots(obs), reward.astype(np.float32).reshape(-1), dones, infos

    def action_masks(self) -> np.ndarray:
        """The legal actions of every slot now, ``[num_envs, n_actions]`` bool (what ``MaskablePPO`` reads)."""
        return self._avail.reshape(self.num_envs, -1).copy()

    def render(self, mode: str | None = None) -> np.ndarray | str | None:
        """Copy 0 drawn by its env in the env's ``render_mode`` (a frame for ``rgb_array``, text for ``ansi``)."""
        if mode is not None and mode != self.render_mode:
            raise ValueError(f"SB3VecEnv.render: the env renders in {self.render_mode!r} (set when it was made)")
        return self._render_copy(0)

    def get_images(self) -> list[np.ndarray | None]:
        """Each slot's copy drawn (``rgb_array``): one frame per copy, shared by its agents' slots."""
        frames = [self._render_copy(e) for e in range(self.n_copies)]
        return [frames[i // self.n_agents] for i in range(self.num_envs)]

    def close(self) -> None:
        self._adapter.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of the env behind each slot (one vector env behind all of them, or its copy's env)."""
        if attr_name in _PER_SLOT_METHODS:
            return [getattr(self, attr_name) for _ in self._get_indices(indices)]
        return [getattr(self._env_of_slot(i), attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for env in self._envs_of(indices):
            setattr(env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list:
        """``action_masks``: each slot's mask; any other method is called once on each env behind the slots (once
        for a vector env) and its result given to each of those slots."""
        slots = list(self._get_indices(indices))
        if method_name in _PER_SLOT_METHODS:
            rows = getattr(self, method_name)(*method_args, **method_kwargs)
            return [rows[i] for i in slots]
        results = {id(env): getattr(env, method_name)(*method_args, **method_kwargs) for env in self._envs_of(slots)}
        return [results[id(self._env_of_slot(i))] for i in slots]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """True for SB3's ``Monitor`` (every slot reports its ``episode`` infos), False for any other wrapper."""
        return [wrapper_class is Monitor] * len(list(self._get_indices(indices)))

    # ----------------------------------------------------------- helpers
    def _slots(self, obs: np.ndarray, copies: np.ndarray | None = None) -> np.ndarray:
        """Observations ``[E', N, obs_dim]`` of all copies (or of ``copies``) as slot rows ``[E' * N, width]``."""
        if self.agent_id:
            ids = self._ids if copies is None else self._ids[: len(copies)]
            obs = np.concatenate([obs if copies is None else obs[copies], ids], axis=2)
        elif copies is not None:
            obs = obs[copies]
        return obs.reshape(-1, self.observation_space.shape[0])

    def _joint_actions(self, actions: Any) -> tuple[np.ndarray, bool]:
        """The slots' actions as ``[n_copies, n_agents]`` (masked ones replaced where ``masked_actions`` says so),
        and whether any action played is masked."""
        flat = np.asarray(actions)
        if flat.size != self.num_envs or not np.issubdtype(flat.dtype, np.integer):
            raise ValueError(
                f"SB3VecEnv.step: give {self.num_envs} int actions (one per slot, n_copies x n_agents), "
                f"got {flat.dtype} of shape {flat.shape}"
            )
        joint = flat.reshape(self.n_copies, self.n_agents)
        inside = (joint >= 0) & (joint < self._avail.shape[2])
        legal = np.take_along_axis(self._avail, np.where(inside, joint, 0)[..., None], axis=2)[..., 0] & inside
        if self.masked_actions == "first_legal":
            return np.where(legal, joint, self._avail.argmax(axis=2)), False
        return joint, not legal.all()

    def _episode_infos(self, infos: list[dict], copies: np.ndarray, final: np.ndarray, t: Any) -> None:
        """Fill the infos of the slots of ``copies``, whose episodes ended (their last observations ``final``)."""
        elapsed = round(time.time() - self._t0, 6)
        for k, e in enumerate(copies.tolist()):
            won = t.won[e]
            truncated = bool(t.truncated[e])
            for j in range(self.n_agents):
                info = infos[e * self.n_agents + j]
                info["terminal_observation"] = final[k * self.n_agents + j]
                info["TimeLimit.truncated"] = truncated
                info["episode"] = {"r": round(float(self._returns[e, j]), 6), "l": int(self._lengths[e]), "t": elapsed}
                if not np.isnan(won):
                    info["is_success"] = bool(won)
        self._returns[copies] = 0
        self._lengths[copies] = 0

    def _env_of_slot(self, slot: int) -> Any:
        a = self._adapter
        vec = getattr(a, "vec", None)
        return vec if vec is not None else a.envs[slot // self.n_agents]  # type: ignore[attr-defined]

    def _envs_of(self, indices: VecEnvIndices | Iterable[int]) -> list[Any]:
        """The distinct envs behind the slots ``indices``, each once."""
        envs = {id(env): env for env in (self._env_of_slot(i) for i in self._get_indices(indices))}  # type: ignore[arg-type]
        return list(envs.values())

    def _render_copy(self, e: int) -> Any:
        vec = getattr(self._adapter, "vec", None)
        return vec.render(e) if vec is not None else self._env_of_slot(e * self.n_agents).render()

    def __repr__(self) -> str:
        return (
            f"SB3VecEnv({self.n_copies} copies x {self.n_agents} agents = {self.num_envs} slots, "
            f"obs {self.observation_space.shape[0]}, actions {self.action_space.n}, agent_id={self.agent_id}, "
            f"reward={self.reward!r}, masked_actions={self.masked_actions!r})"
        )


def _agents_differ(adapter: VectorAdapter) -> bool:
    """Whether the agents' own observation or action spaces differ (then the padding hides who is who)."""
    vec = getattr(adapter, "vec", None)
    own = [getattr(vec, name, None) for name in ("agent_observation_spaces", "agent_action_spaces")]
    if all(isinstance(spaces_of, dict) for spaces_of in own):
        return any(any(s != next(iter(d.values())) for s in d.values()) for d in own)
    return len(set(adapter.obs_sizes)) > 1 or len(set(adapter.agent_actions)) > 1
