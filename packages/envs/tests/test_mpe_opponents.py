"""The paper's pretrained opponents: the converted numpy actors against the original networks, and their strength.

``tests/data/epymarl/`` (``tools/convert_epymarl_opponents.py``) holds observations of
our envs with the logits and greedy actions of EPyMARL's original torch networks,
and the paper's other agents (its predators and good agents) converted the same way.
"""

from pathlib import Path

import numpy as np
import pytest

import troupe_envs
from troupe_envs.mpe.pretrained import PAPER_ACTION_ORDER, PretrainedPolicy, load
from troupe_envs.mpe.pretrained.play import chaser, landmark_guard, team_returns

DATA = Path(__file__).parent / "data" / "epymarl"
RECORDED = np.load(DATA / "recorded.npz")
PREDATORS = [f"adversary_{i}" for i in range(3)]
GOOD = ["agent_0", "agent_1"]
# the README's table: mean and standard error over 500 episodes (seeds 0-499), tools/measure_mpe_opponents.py
TABLE = {
    "mpe/predator-prey-pt-v0": {
        "random": {"troupe": (6.78, 0.96), "paper": (0.78, 0.31)},
        "chaser": {"troupe": (49.86, 3.14), "paper": (9.60, 1.12)},
        "paper's team": {"troupe": (88.98, 5.15), "paper": (15.96, 1.72)},
    },
    "mpe/adversary-pt-v0": {
        "random": {"troupe": (-7.28, 1.10), "paper": (-5.91, 1.03)},
        "guards": {"troupe": (20.36, 0.69), "paper": (25.81, 0.72)},
        "paper's team": {"troupe": (16.74, 0.66), "paper": (16.59, 0.65)},
    },
}
EPISODES = 100


def teams(task: str) -> dict[str, dict]:
    if task == "mpe/predator-prey-pt-v0":
        return {
            "random": dict.fromkeys(PREDATORS),
            "chaser": {a: chaser() for a in PREDATORS},
            "paper's team": {a: PretrainedPolicy(DATA / f"predator_{i}.npz") for i, a in enumerate(PREDATORS)},
        }
    return {
        "random": dict.fromkeys(GOOD),
        "guards": {a: landmark_guard(i) for i, a in enumerate(GOOD)},
        "paper's team": {a: PretrainedPolicy(DATA / f"good_{i}.npz") for i, a in enumerate(GOOD)},
    }


@pytest.mark.parametrize("scenario, size", [("predator_prey", 14), ("adversary", 8)])
def test_the_numpy_actor_picks_the_original_networks_action(scenario, size):
    policy = load(scenario, "paper")
    obs, logits, actions = (RECORDED[f"{scenario}/{key}"] for key in ("obs", "logits", "action"))
    assert obs.shape == (2000, size) and policy.obs_dim == size
    mine = np.array([policy.logits(o) for o in obs])
    np.testing.assert_allclose(mine, logits, rtol=0, atol=1e-4)
    np.testing.assert_array_equal([policy(o) for o in obs], actions)
    assert len(np.unique(actions)) == 5  # every action is exercised


def test_the_action_order_is_remapped():
    """Without the remap the paper's prey runs off the field even against random predators."""
    policy = load("predator_prey", "paper")
    assert PAPER_ACTION_ORDER == (0, 2, 1, 4, 3)

    def not_remapped(obs):
        return PAPER_ACTION_ORDER[policy(obs)]

    returns = {}
    for name, prey in (("remapped", policy), ("not remapped", not_remapped)):
        env = troupe_envs.make("mpe/predator-prey-v0", opponent_policy={"agent_0": prey})
        rng = np.random.default_rng(0)
        total = 0.0
        for k in range(20):
            env.reset(seed=k)
            while env.agents:
                env.step({a: int(rng.integers(5)) for a in env.agents})
                total += env.scenario.rewards(env.world)[3]  # the prey's own reward
        returns[name] = total / 20
    assert returns["remapped"] > -10 and returns["not remapped"] < -40, returns


@pytest.mark.parametrize("task", list(TABLE))
def test_the_opponents_strength_table(task):
    """100 of the README's 500 seeded episodes: each mean within 3 standard errors (of 100 episodes)."""
    measured = {}
    for name, team in teams(task).items():
        for opponent in ("troupe", "paper"):
            returns = team_returns(troupe_envs.make(task, opponent=opponent), team, EPISODES, seed=0)
            mean, error = TABLE[task][name][opponent]
            tolerance = 3 * error * np.sqrt(500 / EPISODES)
            assert abs(returns.mean() - mean) <= tolerance, (name, opponent, returns.mean(), mean, tolerance)
            measured[name, opponent] = returns.mean()
    if task == "mpe/predator-prey-pt-v0":  # the paper's prey is caught far less often than ours
        for name in TABLE[task]:
            assert measured[name, "paper"] < measured[name, "troupe"] / 3, measured
    else:  # scripted guards do better against the paper's adversary than against ours
        assert measured["guards", "paper"] > measured["guards", "troupe"] + 3, measured


def test_the_pt_tasks_play_the_papers_opponents_by_default():
    for task, scenario, agent in (
        ("mpe/predator-prey-pt-v0", "predator_prey", "agent_0"),
        ("mpe/adversary-pt-v0", "adversary", "adversary_0"),
    ):
        default, ours = troupe_envs.make(task), troupe_envs.make(task, opponent="troupe")
        assert default.config.opponent == "paper" and ours.config.opponent == "troupe"
        (_, name, policy), (_, _, our_policy) = default._opponents[0], ours._opponents[0]
        assert name == agent and policy.path.name == f"{scenario}_paper.npz"
        assert our_policy.path.name == f"{scenario}_troupe.npz"
        assert "EPyMARL" in policy.info["source"] and policy.info["episodes"] == 25_000


def test_the_licence_notice_ships_with_the_weights():
    notice = (Path(troupe_envs.__file__).parent / "mpe" / "pretrained" / "NOTICE-EPYMARL").read_text()
    assert "Apache License" in notice and "Version 2.0" in notice and "4bcbb1c" in notice
    for scenario in ("predator_prey", "adversary"):
        assert "NOTICE-EPYMARL" in load(scenario, "paper").info["licence"]
