"""Many seeds in one process (issue 19): stacked networks, a seed group's runs against the same seeds alone.

A run of a group must be the run of its seed alone: bit for bit in a group
of one, to float rounding of batched products in a group of several (the
documented difference), with its own counters, generators and files.
"""

from __future__ import annotations

import contextlib
import json

import numpy as np
import pytest
import torch as th
from torch import nn

import troupe_envs
from troupe_baselines import COMA, IA2C, IPPO, IQL, MADDPG, QMIX, VDN, CentralV, SeedGroup
from troupe_baselines.cli import train_main
from troupe_baselines.common.networks import AgentNetwork, CriticNetwork
from troupe_baselines.common.stacking import clip_and_step_seeds, share_memory, stack_modules
from troupe_baselines.qmix import QMixer

TASK = "lbf/8x8-2p-3f-v0"
SMALL = {"field_size": 5, "max_num_food": 2, "max_cycles": 25}


def vector(n: int):
    return troupe_envs.make_vec(TASK, n, **SMALL)


def max_difference(a, b) -> float:
    pa, pb = a.get_parameters(), b.get_parameters()
    return max((pa[m][k] - pb[m][k]).abs().max().item() for m in pa for k in pa[m])


# ------------------------------------------------------------------ stacked networks
@pytest.mark.parametrize("use_rnn", [True, False], ids=["gru", "mlp"])
@pytest.mark.parametrize("share", [True, False], ids=["shared", "per-agent"])
def test_a_stacked_agent_network_is_its_runs_networks_side_by_side(use_rnn, share):
    th.manual_seed(0)
    nets = [AgentNetwork(5, 4, 3, 16, use_rnn, share, True) for _ in range(3)]
    stacked = stack_modules(nets)
    obs, h0 = th.randn(3 * 4, 7, 3, 5), th.randn(3 * 4, 3, 16)
    blocks = list(zip(nets, obs.view(3, 4, 7, 3, 5), h0.view(3, 4, 3, 16)))
    out = stacked.forward_sequence(obs, h0)
    expected = th.cat([net.forward_sequence(o, h) for net, o, h in blocks])
    assert th.allclose(out, expected, atol=1e-6)
    out.square().sum().backward()
    for net, o, h in blocks:
        net.forward_sequence(o, h).square().sum().backward()
    for name, p in stacked.named_parameters():
        for k, net in enumerate(nets):
            assert th.allclose(p.grad[k], dict(net.named_parameters())[name].grad, atol=1e-5), name
    q, h = stacked(obs[:, 0], h0)
    alone = [net(o[:, 0], hh) for net, o, hh in blocks]
    assert th.allclose(q, th.cat([a for a, _ in alone]), atol=1e-6)
    assert th.allclose(h, th.cat([b for _, b in alone]), atol=1e-6)
    q_np, h_np = stacked.act(obs[:, 0].numpy(), h0.numpy())  # the numpy path of acting
    assert np.allclose(q_np, q.detach().numpy(), atol=1e-5) and np.allclose(h_np, h.detach().numpy(), atol=1e-5)


def test_a_stacked_mixer_and_critic_are_their_runs_side_by_side():
    th.manual_seed(1)
    mixers = [QMixer(3, 6) for _ in range(2)]
    q, s = th.randn(2 * 5, 7, 3), th.randn(2 * 5, 7, 6)
    expected = th.cat([m(a, b) for m, a, b in zip(mixers, q.view(2, 5, 7, 3), s.view(2, 5, 7, 6))])
    assert th.allclose(stack_modules(mixers)(q, s), expected, atol=1e-5)
    critics = [CriticNetwork(6, 1, 3, 16, share_parameters=False) for _ in range(2)]
    x = th.randn(2 * 5, 7, 3, 6)
    expected = th.cat([c(a) for c, a in zip(critics, x.view(2, 5, 7, 3, 6))])
    assert th.allclose(stack_modules(critics)(x), expected, atol=1e-6)


def test_layers_without_a_stacked_form_are_refused():
    with pytest.raises(TypeError, match="LayerNorm"):
        stack_modules([nn.Sequential(nn.Linear(2, 2), nn.LayerNorm(2)) for _ in range(2)])


def test_runs_share_the_stacks_memory_and_see_every_update():
    nets = [AgentNetwork(5, 4, 2, 8, True) for _ in range(2)]
    stacked = stack_modules(nets)
    share_memory(stacked, nets)
    obs = np.random.default_rng(0).normal(size=(4, 2, 5)).astype(np.float32)
    nets[1].act(obs[2:])  # its numpy views of the parameters are made now ...
    with th.no_grad():
        stacked.fc2[0].weight.add_(1.0)  # ... and an update of the stacks shows in them
    assert th.equal(nets[1].fc2[0].weight, stacked.fc2[0].weight[1])
    assert np.allclose(nets[1].act(obs[2:])[0], stacked.act(obs)[0][2:], atol=1e-6)


def test_each_run_is_clipped_by_its_own_gradient_norm_and_stepped_as_alone():
    th.manual_seed(2)
    layers = [nn.Linear(4, 3) for _ in range(2)]
    stacked = stack_modules(layers)
    x = th.randn(2 * 6, 4)
    scale = th.tensor([1.0, 100.0])  # run 1's gradient is far above the clip, run 0's below
    losses = (stacked(x).view(2, 6, 3).square().sum((1, 2))) * scale
    optimizer = th.optim.Adam(stacked.parameters(), lr=0.1)
    norms = clip_and_step_seeds(optimizer, losses, max_norm=1.0)
    for k, layer in enumerate(layers):
        alone = th.optim.Adam(layer.parameters(), lr=0.1)
        loss = layer(x.view(2, 6, 4)[k]).square().sum() * scale[k]
        loss.backward()
        norm = nn.utils.clip_grad_norm_(list(layer.parameters()), 1.0)
        alone.step()
        assert norms[k] == pytest.approx(float(norm), rel=1e-5)
        assert th.allclose(stacked.weight[k], layer.weight, atol=1e-6)
        assert th.allclose(stacked.bias[k], layer.bias, atol=1e-6)


# ------------------------------------------------------------------ groups against runs alone
def test_a_group_of_one_seed_is_the_run_alone_bit_for_bit():
    group = SeedGroup(IA2C, vector(4), seeds=[3]).learn(600)
    alone = IA2C(vector(4), seed=3).learn(600)
    run = group.runs[0]
    assert run.num_timesteps == alone.num_timesteps and list(run.ep_returns) == list(alone.ep_returns)
    assert max_difference(run, alone) == 0.0


FIXED = "mpe/spread-v0"  # episodes of a fixed length: every run's collections end where they end alone


def fixed(n: int):
    return troupe_envs.make_vec(FIXED, n, max_cycles=20)


CASES = [
    (IA2C, {}, fixed, 4, 1200),
    (CentralV, {"rollout_steps": 5}, vector, 4, 1200),  # segments: pieces padded to the same rows per run
    (IPPO, {"epochs": 2}, fixed, 2, 1000),
    (QMIX, {"batch_size": 4, "buffer_size": 50}, fixed, 1, 500),
    (IQL, {"batch_size": 4, "buffer_size": 50, "share_parameters": False, "use_rnn": False}, fixed, 1, 500),
    (VDN, {"batch_size": 4, "buffer_size": 50, "standardise_rewards": True}, fixed, 2, 500),
]


@pytest.mark.parametrize(
    ("cls", "hyper", "make", "n_envs", "steps"),
    CASES,
    ids=["ia2c", "central_v-segments", "ippo", "qmix", "iql", "vdn"],
)
def test_each_run_of_a_group_is_its_seed_alone_to_float_rounding(cls, hyper, make, n_envs, steps):
    seeds = [5, 9]
    group = SeedGroup(cls, make(n_envs * len(seeds)), seeds, **hyper).learn(steps)
    assert group.runs[0].n_updates > 0
    for run, seed in zip(group.runs, seeds):
        alone = cls(make(n_envs), seed=seed, **hyper).learn(run.num_timesteps)
        assert run.seed == seed and run.config.n_envs == n_envs
        assert (run.num_timesteps, run.n_episodes, run.n_updates) == (
            alone.num_timesteps,
            alone.n_episodes,
            alone.n_updates,
        )
        assert np.allclose(list(run.ep_returns), list(alone.ep_returns), atol=1e-4)
        assert max_difference(run, alone) < 1e-4


@pytest.mark.parametrize(("cls", "hyper"), [(IA2C, {}), (QMIX, {"batch_size": 4, "buffer_size": 50})])
def test_with_episodes_of_different_lengths_each_run_keeps_its_own_schedule(cls, hyper):
    """The documented difference: a collection lasts until every run's copies have finished an episode."""
    n_envs = 2 if cls is IA2C else 1
    group = SeedGroup(cls, vector(3 * n_envs), seeds=[0, 1, 2], **hyper).learn(1500)
    every = getattr(group.runs[0].config, "train_every", None)
    for run in group.runs:
        assert run.num_timesteps >= 1500 and run.n_episodes > 0
        if every is not None:  # one update per episode once the buffer holds a batch, at most a collection late
            assert run.n_episodes - 4 - 3 <= run.n_updates <= run.n_episodes - 3
        else:
            assert run.n_updates == run._n_collections  # one update per collection
    if every is not None:  # whole episodes only: the runs' steps differ with their episodes
        assert len({run.num_timesteps for run in group.runs}) > 1
    else:  # every copy steps in every collection: the runs' steps are equal, pieces included
        assert len({run.num_timesteps for run in group.runs}) == 1


def test_the_runs_optimiser_state_is_the_groups_so_a_checkpoint_resumes_alone(tmp_path):
    group = SeedGroup(IA2C, vector(2 * 2), seeds=[0, 1]).learn(300)
    stacked = group.twin.actor_optimizer
    first = next(iter(stacked.state.values()))
    own = next(iter(group.runs[1].actor_optimizer.state.values()))
    assert th.equal(own["exp_avg"], first["exp_avg"][1]) and int(own["step"]) == int(first["step"]) > 0
    path = group.runs[1].save_checkpoint(tmp_path / "seed1.zip")
    resumed = IA2C.load_checkpoint(path, env=vector(2))
    assert max_difference(resumed, group.runs[1]) == 0.0
    resumed.learn(200, reset_num_timesteps=False)  # goes on alone
    assert resumed.num_timesteps >= 500


def test_a_run_of_a_group_saves_and_loads_as_an_ordinary_model(tmp_path):
    group = SeedGroup(QMIX, vector(2), seeds=[0, 1], batch_size=2, buffer_size=10).learn(200)
    path = group.runs[1].save(tmp_path / "qmix-seed1.zip")
    loaded = QMIX.load(path)
    assert type(loaded) is QMIX and max_difference(loaded, group.runs[1]) == 0.0
    assert group.runs[1].evaluate(vector(1), n_episodes=3, seed=0) == loaded.evaluate(vector(1), n_episodes=3, seed=0)
    assert "SeedGroup(QMIX, seeds=[0, 1], 1 envs per run" in repr(group)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: SeedGroup(COMA, vector(2), seeds=[0, 1]), "COMA cannot train seeds together"),
        (lambda: SeedGroup(MADDPG, vector(2), seeds=[0, 1]), "MADDPG cannot train seeds together"),
        (lambda: SeedGroup(IA2C, vector(5), seeds=[0, 1]), "5 copies, not a multiple of the 2 seeds"),
        (lambda: SeedGroup(IA2C, vector(4), seeds=[0, 1], n_envs=3), "n_envs=3 per run but the env has 4"),
        (lambda: SeedGroup(IA2C, vector(4), seeds=[0, 0]), "seeds must be distinct"),
        (lambda: SeedGroup(IA2C, troupe_envs.make(TASK), seeds=[0, 1]), "trains on every run's copies at once"),
    ],
    ids=["coma", "maddpg", "copies", "n_envs", "duplicate", "single-env"],
)
def test_a_group_refuses_what_it_cannot_train_with_a_clear_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_a_group_wants_one_callback_entry_per_run():
    group = SeedGroup(IA2C, vector(2), seeds=[0, 1])
    with pytest.raises(ValueError, match="one entry \\(or None\\) per run, 2; got 1"):
        group.learn(100, callbacks=[None])


# ------------------------------------------------------------------ troupe-train --seeds
def test_troupe_train_seeds_writes_one_ordinary_run_folder_per_seed(tmp_path, capsys):
    args = ["--algo", "ia2c", "--env", TASK, "--seeds", "0-1", "--timesteps", "600", "--eval-freq", "300"]
    args += ["--eval-episodes", "2", "--out", str(tmp_path), "--no-progress", "--log-formats", "csv"]
    args += ["--set", "n_envs=2"]
    assert train_main(args) == 0
    out = capsys.readouterr().out
    assert "seeds [0, 1] together" in out
    for seed in (0, 1):
        folder = tmp_path / f"ia2c-lbf_8x8-2p-3f-v0-seed{seed}"
        info = json.loads((folder / "run.json").read_text())
        assert info["seed"] == seed and info["seed_group"]["seeds"] == [0, 1] and info["finished"]
        assert info["seed_group"]["folders"] == [f"ia2c-lbf_8x8-2p-3f-v0-seed{s}" for s in (0, 1)]
        assert info["hyperparameters"]["n_envs"] == 2
        with np.load(folder / "evaluations.npz") as ev:
            assert ev["timesteps"][0] == 0 and ev["timesteps"][-1] >= 600 and ev["results"].shape[1] == 2
        assert (folder / "final_model.zip").exists() and (folder / "checkpoints" / "last.zip").exists()
        assert "train/critic_loss" in (folder / "progress.csv").read_text()  # what the stacked update logged
        IA2C.load(folder / "final_model.zip")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--seeds", "0-1", "--seed", "3"], "--seeds trains a run per seed: drop --seed"),
        (["--seeds", "3-1"], "'3-1' is not a list of seeds"),
        (["--seeds", "0,1,0"], "names a seed twice"),
        (["--seeds", "0-1", "--algo", "maddpg"], "MADDPG cannot train seeds together"),
        (["--resume", "nowhere", "--seeds", "0-1"], "nowhere"),
    ],
    ids=["with-seed", "backwards", "twice", "maddpg", "resume-missing"],
)
def test_troupe_train_seeds_refuses_bad_input_in_one_line(tmp_path, capsys, extra, message):
    args = ["--algo", "ia2c", "--env", TASK, "--out", str(tmp_path / "runs"), *extra]
    parse_error = "is not" in message or "twice" in message  # argparse exits with status 2 itself
    with pytest.raises(SystemExit) if parse_error else contextlib.nullcontext():
        assert train_main(args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


# ------------------------------------------------------------------ checkpoints of a group
def _train(tmp_path, name, extra):
    args = ["--algo", "qmix", "--env", TASK, "--eval-freq", "400", "--eval-episodes", "3"]
    args += ["--checkpoint-freq", "400", "--no-progress", "--log-formats", "csv"]
    args += ["--set", "batch_size=4", "--set", "buffer_size=40", "--set", "epsilon_anneal_time=500"]
    out = ["--out", str(tmp_path / name)] if "--resume" not in extra else []
    assert train_main([*args, *out, *extra]) == 0


def test_a_stopped_group_resumes_from_its_runs_checkpoints_to_the_same_files(tmp_path):
    _train(tmp_path, "whole", ["--seeds", "0-2", "--timesteps", "1200"])
    _train(tmp_path, "stopped", ["--seeds", "0-2", "--timesteps", "400"])
    stopped = tmp_path / "stopped" / "qmix-lbf_8x8-2p-3f-v0-seed1"
    assert (stopped / "checkpoints" / "previous.zip").exists()  # the set before the last stays until the next
    _train(tmp_path, "stopped", ["--resume", str(stopped), "--timesteps", "1200"])  # any run of the group
    for seed in (0, 1, 2):
        a = tmp_path / "whole" / f"qmix-lbf_8x8-2p-3f-v0-seed{seed}"
        b = tmp_path / "stopped" / f"qmix-lbf_8x8-2p-3f-v0-seed{seed}"
        with np.load(a / "evaluations.npz") as ea, np.load(b / "evaluations.npz") as eb:
            assert list(ea["timesteps"]) == list(eb["timesteps"]) and len(ea["timesteps"]) >= 4
            assert np.array_equal(ea["results"], eb["results"])
        assert max_difference(QMIX.load(a / "final_model.zip"), QMIX.load(b / "final_model.zip")) == 0.0
        assert json.loads((b / "run.json").read_text())["num_timesteps"] >= 1200


def test_a_group_resumes_from_the_last_set_that_every_run_has(tmp_path):
    from troupe_baselines.common.seed_checkpoints import consistent_checkpoints

    group = SeedGroup(IA2C, vector(4), seeds=[0, 1], n_envs=2)
    paths = [tmp_path / f"seed{s}" / "last.zip" for s in (0, 1)]
    group.learn(200, checkpoint_paths=paths, checkpoint_freq=100)
    first_set = group._collections
    group.learn(100, checkpoint_paths=paths, checkpoint_freq=0)
    paths[1].unlink()  # a stop while the second run's file was written: only its previous one is there
    chosen = consistent_checkpoints([p.parent for p in paths])
    assert chosen == [paths[0].with_name("previous.zip"), paths[1].with_name("previous.zip")]
    resumed = SeedGroup.load_checkpoints(IA2C, chosen, vector(4))
    assert resumed._collections == first_set and resumed.seeds == [0, 1]
    with pytest.raises(ValueError, match="not one checkpoint of one group"):
        SeedGroup.load_checkpoints(IA2C, [paths[0], chosen[1]], vector(4))
    with pytest.raises(ValueError, match="copies in all; the env has 2"):
        SeedGroup.load_checkpoints(IA2C, chosen, vector(2))


@pytest.mark.slow
def test_a_group_learns_as_its_seeds_alone_do():
    """In distribution: with LBF's episodes of different lengths the schedule differs a little (documented)."""
    seeds, steps = [0, 1, 2], 40_000
    group = SeedGroup(IA2C, troupe_envs.make_vec(TASK, 10 * 3), seeds).learn(steps)
    alone = [IA2C(troupe_envs.make_vec(TASK, 10), seed=s).learn(steps) for s in seeds]
    evaluate = lambda m: m.evaluate(troupe_envs.make_vec(TASK, 10), n_episodes=50, seed=7)["mean_return"]  # noqa: E731
    together, apart = [evaluate(m) for m in group.runs], [evaluate(m) for m in alone]
    untrained = evaluate(IA2C(troupe_envs.make_vec(TASK, 10), seed=9))
    assert min(together) > untrained + 0.1 and min(apart) > untrained + 0.1  # both learned
    assert abs(np.mean(together) - np.mean(apart)) < 0.15, (together, apart)
