"""Many seeds in one process: S independent runs of one algorithm and configuration, trained together.

>>> import troupe_envs
>>> from troupe_baselines import IA2C, SeedGroup
>>> group = SeedGroup(IA2C, troupe_envs.make_vec("lbf/8x8-2p-3f-v0", 10 * 4), seeds=[0, 1, 2, 3])
>>> group.learn(200_000)
>>> group.runs[2].save("ia2c-seed2.zip")  # each run is an ordinary model

**What is shared, what is each run's own.**  The env holds ``n_envs`` copies
per run (run ``s`` plays copies ``s * n_envs`` on, each seeded as the run
alone seeds its copies: ``seed + e``), stepped in one call.  The networks of
all runs are stacked (:mod:`~troupe_baselines.common.stacking`): one forward
pass acts for every copy of every run, one forward and backward trains every
run, with each run's gradient its own loss's, clipped by its own norm, and
an elementwise optimiser (Adam) over the stacks, which is S optimisers.
Each run keeps its own generators (acting, batch sampling), replay buffer,
reward statistics, counters, epsilon schedule, logger and callbacks, and
``group.runs[s]`` is an ordinary model of the algorithm whose parameters are
views of the stacks: ``save``, ``evaluate``, ``predict`` and checkpoints work
on it as on any model, and its files are those of a run trained alone.

**How a run of a group differs from the same seed alone.**  A group of one
seed *is* the run alone (same code, same numbers).  With more, the
arithmetic of a batched matrix product and of the stacked GRU's step-by-step
recurrence is not bit-identical to ``nn.Linear``'s and ``nn.GRU``'s, so
parameters agree to float rounding (about 1e-6 after the first updates) and
then drift apart as any two runs on different hardware do.  The schedule
differs in two small ways: a collection of whole episodes lasts until every
copy *of every run* has finished one (on-policy runs then also train on the
pieces that the longer collection played; off-policy runs store the extra
episodes a later collection would have brought), and the off-policy updates
of all runs happen together: a run owed an update by its episodes waits
until every run is owed one (each run still makes one update per
``train_every`` episodes, at most a collection late).  In segment mode
(``rollout_steps``) on-policy collections are the run's own.  The target
networks' value cache is off in a group.

Supported: IQL, VDN, QMIX, IA2C, Central-V, IPPO, MAPPO; COMA and MADDPG
train one seed per process.
"""

from __future__ import annotations

import copy
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from torch import nn

from troupe_baselines.common.base_class import MultiAgentAlgorithm
from troupe_baselines.common.callbacks import CheckpointCallback, crossed
from troupe_baselines.common.config import check_count
from troupe_baselines.common.env_adapter import VectorAdapter, adapt, check_spaces, env_copies
from troupe_baselines.common.io import remove_stale_temporaries
from troupe_baselines.common.off_policy import OffPolicyAlgorithm
from troupe_baselines.common.records import Episodes, Spaces
from troupe_baselines.common.seed_checkpoints import PREVIOUS, Seat
from troupe_baselines.common.seed_rows import RunBuffers, RunLoggers, seed_major, split_by_run
from troupe_baselines.common.stacking import share_memory, share_optimizer_state, stack_modules, stack_optimizer_state
from troupe_baselines.common.utils import limited_threads
from troupe_baselines.common.value_based import ValueBasedAlgorithm
from troupe_baselines.ia2c import IA2C

STACKABLE = (ValueBasedAlgorithm, IA2C)  # IA2C's subclasses too: Central-V, IPPO, MAPPO


class SeedGroup:
    """``len(seeds)`` runs of ``algorithm`` on ``env`` (``n_envs`` copies per run), trained in one process."""

    def __init__(
        self,
        algorithm: type[MultiAgentAlgorithm],
        env: Any,
        seeds: Sequence[int],
        *,
        verbose: int = 0,
        device: str = "cpu",
        episode_limit: int | None = None,
        n_threads: int = 1,
        **hyperparameters: Any,
    ) -> None:
        seeds = [int(s) for s in seeds]
        if not seeds or len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds must be distinct and at least one, got {seeds}")
        if not issubclass(algorithm, STACKABLE):
            raise ValueError(
                f"{algorithm.__name__} cannot train seeds together yet (IQL, VDN, QMIX, IA2C, CentralV, IPPO and "
                "MAPPO can): train one seed a process"
            )
        S = len(seeds)
        copies = env_copies(env)
        if copies is None and isinstance(env, (list, tuple)):
            copies = len(env)
        if copies is None:
            raise ValueError(
                "a seed group trains on every run's copies at once: give troupe_envs.make_vec(task, n_envs * "
                "len(seeds)), a list of n_envs * len(seeds) env factories, or a VectorAdapter"
            )
        if copies % S:
            raise ValueError(f"the env has {copies} copies, not a multiple of the {S} seeds (n_envs copies per run)")
        per_run = copies // S
        if hyperparameters.setdefault("n_envs", per_run) != per_run:
            raise ValueError(
                f"n_envs={hyperparameters['n_envs']} per run but the env has {copies} copies for {S} seeds; "
                f"make {hyperparameters['n_envs'] * S} copies or leave n_envs out"
            )
        self.algorithm, self.seeds, self.per_run = algorithm, seeds, per_run
        common = {"verbose": verbose, "device": device, "n_threads": n_threads, **hyperparameters}
        if S == 1:  # the run alone: its own code, its own numbers
            self.runs = [algorithm(env, seed=seeds[0], episode_limit=episode_limit, **common)]
            return
        adapter = adapt(env, episode_limit, copies, algorithm.uses_state, training=True)
        self._assemble(adapter, [algorithm(_spaces=Spaces.of(adapter), seed=seed, **common) for seed in seeds])

    def _assemble(self, adapter: VectorAdapter, runs: list[MultiAgentAlgorithm]) -> None:
        """The group around its runs: one runner over every copy, the stacked twin, each run's seat."""
        self.runs = runs
        self.runner = runs[0]._runner(adapter)
        self.twin = self._stacked_twin()
        self._owed = np.zeros(len(runs), np.int64)  # off-policy: the updates each run's stored episodes are owed
        self._collections = 0  # of the whole group (a checkpoint of every run is at one of them)
        for s, run in enumerate(runs):
            run.runner = Seat(self, s)

    @classmethod
    def load_checkpoints(
        cls,
        algorithm: type[MultiAgentAlgorithm],
        paths: Sequence[str | Path],
        env: Any,
        *,
        device: str = "cpu",
        n_threads: int = 1,
    ) -> SeedGroup:
        """The group from its runs' checkpoints (:meth:`save_checkpoints`, one collection), ready to ``learn`` on.

        ``env`` must have the group's copies, as when it started; the group
        then continues exactly as it would have without the stop.
        """
        runs = [algorithm.load_checkpoint(path, env=None, device=device, n_threads=n_threads) for path in paths]
        places = [run._resumed_state.get("seed_group") for run in runs]
        if any(place is None for place in places):
            raise ValueError(f"{paths[places.index(None)]} is not a checkpoint of a seed group's run")
        seeds = places[0]["seeds"]
        if [p["index"] for p in places] != list(range(len(seeds))) or {p["collections"] for p in places} != {
            places[0]["collections"]
        }:
            raise ValueError(
                "these checkpoints are not one checkpoint of one group (each run's, in the order of its seeds "
                f"{seeds}, all from one collection)"
            )
        group = cls.__new__(cls)
        group.algorithm, group.seeds, group.per_run = algorithm, seeds, runs[0].config.n_envs
        copies = group.per_run * len(seeds)
        adapter = adapt(env, runs[0].spaces.episode_limit, copies, algorithm.uses_state, training=True)
        if adapter.n_envs != copies:
            raise ValueError(f"the group's runs play {copies} copies in all; the env has {adapter.n_envs}")
        check_spaces(runs[0].spaces, adapter, "this group's runs")
        group._assemble(adapter, runs)
        group._owed[:] = [p["owed"] for p in places]
        group._collections = places[0]["collections"]
        states = [run._resumed_state.pop("env_rngs", None) for run in runs]
        if all(s is not None for s in states):  # every copy's generator where its run left it
            group.runner.env.set_rng_states([state for run_states in states for state in run_states])
        return group

    def save_checkpoints(self, paths: Sequence[str | Path]) -> list[Path]:
        """Every run's resumable checkpoint (``paths[s]``), all at this collection.

        Each run's previous checkpoint stays beside it as ``previous.zip`` until
        the next, so that a stop while the runs' files are written leaves one
        complete set (:func:`consistent_checkpoints` finds it).
        """
        out = []
        for run, path in zip(self.runs, paths):
            path = Path(path)
            if path.exists():
                os.replace(path, path.with_name(PREVIOUS))
            out.append(run.save_checkpoint(path))
        return out

    # ------------------------------------------------------------------ the stacked twin
    def _stacked_twin(self) -> MultiAgentAlgorithm:
        """A shallow copy of run 0 whose networks and optimisers are the stacks of every run's.

        Its ``train`` (the algorithm's own) then trains every run at once; its
        buffer samples each run's, its logger writes to each run's, its reward
        statistics are each run's (``_seed_runs``).
        """
        runs, first = self.runs, self.runs[0]
        twin = copy.copy(first)
        twin.n_seeds, twin._seed_runs = len(runs), runs
        stacked_of: dict[int, nn.Parameter] = {}
        for name, module in first._modules().items():
            stacked = stack_modules([run._modules()[name] for run in runs])
            for (_, own), (_, param) in zip(module.named_parameters(), stacked.named_parameters()):
                stacked_of[id(own)] = param
            share_memory(stacked, [run._modules()[name] for run in runs])
            for sub in stacked.modules():
                if hasattr(sub, "_after_stacking"):
                    sub._after_stacking()
            setattr(twin, name, stacked)
        for name, optimizer in first._optimizers().items():
            attribute = next(k for k, v in vars(first).items() if v is optimizer)
            groups = [{**g, "params": [stacked_of[id(p)] for p in g["params"]]} for g in optimizer.param_groups]
            stacked_optimizer = type(optimizer)(groups)
            stack_optimizer_state(stacked_optimizer, [run._optimizers()[name] for run in runs])  # resumed runs'
            setattr(twin, attribute, stacked_optimizer)
        twin.rng = None  # the twin never draws: each run acts and samples with its own generator
        twin.runner = None
        twin.logger = RunLoggers(runs)
        if isinstance(first, OffPolicyAlgorithm):
            twin.buffer = RunBuffers(runs)
            twin.target_cache = None
        self.twin = twin
        self._optimizer_state_shared = False
        self._share_optimizer_state()  # at once for resumed runs; after the first update for new ones
        return twin

    def _share_optimizer_state(self) -> None:
        """After the first update, each run's optimiser state is a view of the stacked one's (for checkpoints)."""
        stacked = self.twin._optimizers()
        if any(not optimizer.state for optimizer in stacked.values()):  # not made yet (before the first update)
            return
        for name, optimizer in stacked.items():
            share_optimizer_state(optimizer, [run._optimizers()[name] for run in self.runs])
        self._optimizer_state_shared = True

    def _policy_step(self, obs: np.ndarray, avail: np.ndarray, hidden: Any, mode: str) -> tuple[np.ndarray, Any]:
        """One stacked forward pass for every copy; then each run chooses its copies' actions with its generator."""
        out, hidden = self.twin.policy.act(obs, hidden)
        E = self.per_run
        actions = [
            run._actions_from(out[s * E : (s + 1) * E], avail[s * E : (s + 1) * E], mode)
            for s, run in enumerate(self.runs)
        ]
        return np.concatenate(actions), hidden

    # ------------------------------------------------------------------ learning
    def learn(
        self,
        total_timesteps: int,
        callbacks: Sequence[BaseCallback | list[BaseCallback] | None] | None = None,
        log_interval: int = 10,
        progress_bar: bool = False,
        checkpoint_paths: Sequence[str | Path] | None = None,
        checkpoint_freq: int = 0,
        on_checkpoint: Callable[[Path], None] | None = None,
    ) -> SeedGroup:
        """Train every run until each has ``total_timesteps`` env steps more than the least trained has now.

        ``callbacks[s]`` are run ``s``'s (SB3 callbacks, e.g. its evaluations),
        called after every collection as in ``learn``; one returning ``False``
        stops the group.  With ``checkpoint_paths`` (one per run) every run's
        checkpoint is written (:meth:`save_checkpoints`) whenever the least
        trained run passes a multiple of ``checkpoint_freq`` steps (0: at the
        end only), and at the end; then ``on_checkpoint(the first run's path)``.
        """
        check_count("total_timesteps", total_timesteps, ge=0)
        if len(self.runs) == 1:
            checkpoints = (checkpoint_paths, checkpoint_freq, on_checkpoint)
            return self._learn_alone(total_timesteps, callbacks, log_interval, progress_bar, *checkpoints)
        if callbacks is not None and len(callbacks) != len(self.runs):
            raise ValueError(f"callbacks: one entry (or None) per run, {len(self.runs)}; got {len(callbacks)}")
        lists = [CallbackList(c) if isinstance(c, list) else c for c in (callbacks or [None] * len(self.runs))]
        starts = [run.num_timesteps for run in self.runs]
        target = min(starts) + total_timesteps
        for run, cb in zip(self.runs, lists):
            run._callback = cb
            if cb is not None:
                cb.init_callback(run)
                cb.on_training_start(locals(), globals())
        for path in checkpoint_paths or ():
            remove_stale_temporaries(Path(path).parent)  # of a write that a kill interrupted
        bar = self._progress_bar(target, starts) if progress_bar else None
        start, last_checkpoint = time.perf_counter(), min(starts)
        with limited_threads(self.runs[0].n_threads):
            keep_going = True
            while keep_going and min(run.num_timesteps for run in self.runs) < target:
                parts = self._learn_step()
                for s, (run, part, cb) in enumerate(zip(self.runs, parts, lists)):
                    steps = self._account(run, part)
                    if bar is not None:
                        bar.update(steps)
                    if log_interval and run._n_collections % log_interval == 0:
                        run._dump_logs(start, starts[s])
                    if cb is not None:
                        cb.update_locals(locals())
                        keep_going = cb.on_step() and keep_going
                self._collections += 1
                now = min(run.num_timesteps for run in self.runs)
                if checkpoint_paths is not None and crossed(last_checkpoint, now, checkpoint_freq):
                    self._checkpoint(checkpoint_paths, on_checkpoint)
                last_checkpoint = now
            if bar is not None:
                bar.close()
            self._end(lists, checkpoint_paths, on_checkpoint)
        return self

    def _progress_bar(self, target: int, starts: list[int]) -> Any:
        from tqdm.auto import tqdm

        bar = tqdm(total=target * len(self.runs), unit="step", desc=f"{self.algorithm.name} x{len(self.runs)}")
        bar.update(sum(min(step, target) for step in starts))
        return bar

    def _end(
        self,
        callbacks: list[BaseCallback | None],
        checkpoint_paths: Sequence[str | Path] | None,
        on_checkpoint: Callable[[Path], None] | None,
    ) -> None:
        """The end of ``learn``: the callbacks' ``on_training_end``, then every run's checkpoint."""
        for cb in callbacks:
            if cb is not None:
                cb.on_training_end()
        if checkpoint_paths is not None:
            self._checkpoint(checkpoint_paths, on_checkpoint)
        for run in self.runs:
            run._callback = None

    def _checkpoint(self, paths: Sequence[str | Path], on_checkpoint: Callable[[Path], None] | None) -> None:
        written = self.save_checkpoints(paths)
        if on_checkpoint is not None:
            on_checkpoint(written[0])

    def _learn_alone(
        self,
        total_timesteps: int,
        callbacks: Sequence[Any] | None,
        log_interval: int,
        progress_bar: bool,
        checkpoint_paths: Sequence[str | Path] | None,
        checkpoint_freq: int,
        on_checkpoint: Callable[[Path], None] | None,
    ) -> SeedGroup:
        """A group of one: the run's own ``learn``, a ``CheckpointCallback`` writing its checkpoints."""
        given = None if callbacks is None else callbacks[0]
        cbs = [] if given is None else given if isinstance(given, list) else [given]
        if checkpoint_paths is not None:
            cbs.append(CheckpointCallback(checkpoint_freq, Path(checkpoint_paths[0]).parent, on_save=on_checkpoint))
        self.runs[0].learn(total_timesteps, cbs or None, log_interval, progress_bar, reset_num_timesteps=False)
        return self

    def _account(self, run: MultiAgentAlgorithm, part: Episodes) -> int:
        """A run's counters after a collection, as its own ``learn`` keeps them; returns its steps."""
        run.n_updates = self.twin.n_updates
        return run._count_collection(part)

    def _learn_step(self) -> list[Episodes]:
        """One collection of every copy, split by run; then the updates it brings (the family's rule)."""
        twin, runs = self.twin, self.runs
        # the runner seeds the copies when it opens their rows, before a run's first episode as alone
        seeds = [seed + e for seed in self.seeds for e in range(self.per_run)] if runs[0].n_episodes == 0 else None
        on_policy = isinstance(twin, IA2C)
        segment = twin.config.rollout_steps if on_policy else None
        episodes = self.runner.run(self._policy_step, "explore", seed=seeds, segment=segment, pieces=on_policy)
        parts = split_by_run(episodes, len(runs), self.per_run)
        if on_policy:
            twin.logger.record("train/loss", twin.train(seed_major(parts)))
            if not self._optimizer_state_shared:
                self._share_optimizer_state()
            return parts
        every = twin.config.train_every
        for s, (run, part) in enumerate(zip(runs, parts)):
            run.buffer.add_episodes(part.batch, part.lengths)
            before = run.n_episodes  # counted up by learn() after this step
            self._owed[s] += (before + len(part.lengths)) // every - before // every
        while self._owed.min() > 0 and twin.buffer.can_sample(twin.config.batch_size):
            twin.logger.record("train/loss", twin.train())
            self._owed -= 1
            if not self._optimizer_state_shared:
                self._share_optimizer_state()
        if not twin.buffer.can_sample(twin.config.batch_size):
            self._owed[:] = 0  # as alone: no updates are owed before the buffer can fill a batch
        return parts

    def __repr__(self) -> str:
        steps = [run.num_timesteps for run in getattr(self, "runs", [])]
        return f"SeedGroup({self.algorithm.__name__}, seeds={self.seeds}, {self.per_run} envs per run, steps={steps})"
