"""SMAC-lite's vector env plays exactly the single envs' battles: N copies beside N single envs, every map."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from vector_equivalence import assert_plays_like_single_envs

import troupe_envs
from troupe_envs import smaclite_v0

SMAC_TASKS = troupe_envs.tasks("smaclite")
MAPS = [t.split("/")[1].rsplit("-v", 1)[0] for t in SMAC_TASKS]


def legal(infos, rng):
    masks = infos["action_mask"]
    return (rng.random(masks.shape) * masks).argmax(axis=2)


@pytest.mark.parametrize("task_id", SMAC_TASKS)
def test_every_map_plays_like_single_envs(task_id):
    # a short time limit: every copy restarts several times, battles are fought and some end in the limit
    ended = assert_plays_like_single_envs(
        lambda n: troupe_envs.make_vec(task_id, n, max_cycles=24),
        lambda: troupe_envs.make(task_id, max_cycles=24),
        num_envs=3,
        seed=7,
        steps=60,
    )
    assert ended >= 3 * 2


@pytest.mark.parametrize(
    "options",
    [
        dict(map_name="3m"),  # whole battles: every copy wins or loses several times
        dict(map_name="MMM2", reward_only_positive=False, reward_defeat=-1.0, state_last_action=False),
        dict(map_name="2s3z", reward_scale=False, reward_death_value=5.0),
    ],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()),
)
def test_options_and_whole_battles_play_like_single_envs(options):
    ended = assert_plays_like_single_envs(
        lambda n: smaclite_v0.vector_env(n, **options),
        lambda: smaclite_v0.parallel_env(**options),
        num_envs=4,
        seed=3,
        steps=70,
    )
    assert ended >= 4


def test_battles_are_won_lost_and_reported_per_copy():
    """Focus fire wins 3m most of the time and standing still loses it: ``battle_won`` says which copy won."""
    vec = troupe_envs.make_vec("smaclite/3m-v0", 32, seed=0)
    _, infos = vec.reset()
    battle = vec._game.battle
    won = lost = 0
    for _ in range(40):
        masks = infos["action_mask"].astype(bool)
        health = battle.hp[:, 3:] + battle.shield[:, 3:]  # the enemies'
        weakest = np.where(masks[:, :, 6:], health[:, None, :], np.inf).argmin(axis=2)  # [copies, agents]
        fire = masks[:, :, 6:].any(axis=2)
        actions = np.where(fire, 6 + weakest, np.where(masks[:, :, 4], 4, 1))
        actions = np.where(masks[:, :, 0], 0, actions)  # the dead no-op
        _, rewards, terminations, _, infos = vec.step(actions)
        ended = infos["_final"]
        assert infos["battle_won"].shape == (32,) and infos["final_battle_won"].dtype == bool
        won += int((ended & infos["final_battle_won"]).sum())
        lost += int((ended & ~infos["final_battle_won"]).sum())
        assert not infos["battle_won"][ended].any()  # the restarted copies have not won yet
        np.testing.assert_array_equal(terminations[:, 0], ended)  # no time-outs in 40 steps of 3m
        assert (rewards >= 0).all() and (rewards == rewards[:, :1]).all()  # SMAC's team reward, positive only
    assert won >= 0.8 * (won + lost) and won + lost >= 32


def test_masked_actions_raise_naming_the_copy_and_agent_or_stop():
    vec = troupe_envs.make_vec("smaclite/3m-v0", 4, seed=0)
    _, infos = vec.reset()
    state = vec.state()
    actions = np.ones((4, 3), np.int64)
    actions[2, 1] = 6  # the enemies start out of range
    with pytest.raises(ValueError, match=r"action 6 for agent 'agent_1' in env 2 is not available: enemy 0 is dead"):
        vec.step(actions)
    np.testing.assert_array_equal(vec.state(), state)  # a rejected step changes nothing
    with pytest.raises(ValueError, match=r"action 9 for agent 'agent_0' in env 0 is not in Discrete\(9\)"):
        vec.step(np.full((4, 3), 9))
    with pytest.raises(ValueError, match=r"action 0 for agent 'agent_0' in env 0 is not available: no-op is only"):
        vec.step(np.zeros((4, 3), np.int64))
    # with unavailable_actions="stop" a masked action stops the unit, as in the single env
    lenient = troupe_envs.make_vec("smaclite/3m-v0", 4, seed=0, unavailable_actions="stop")
    single = troupe_envs.make("smaclite/3m-v0", unavailable_actions="stop")
    lenient.reset()
    single.reset(seed=2)
    rng = np.random.default_rng(1)
    for _ in range(30):
        anything = rng.integers(0, 9, (4, 3))
        _, rewards, _, _, infos = lenient.step(anything)
        s_obs, s_rewards, _, _, _ = single.step(dict(zip(single.possible_agents, anything[2].tolist())))
        np.testing.assert_array_equal(infos["final_obs"][2], np.stack(list(s_obs.values())))
        np.testing.assert_array_equal(infos["final_state"][2], single.state())
        np.testing.assert_array_equal(rewards[2], list(s_rewards.values()))
        if not single.agents:
            break


def test_spaces_state_render_repr_and_pickling():
    vec = troupe_envs.make_vec("smaclite/MMM2-v0", 3, seed=4, render_mode="rgb_array", max_cycles=50)
    single = troupe_envs.make("smaclite/MMM2-v0", render_mode="rgb_array")
    assert vec.single_observation_space.shape == (10, 176) and vec.single_action_space.nvec.tolist() == [18] * 10
    assert vec.state_space.shape == (3, 322) and vec.single_state_space == single.state_space
    assert repr(vec) == "<SMACliteVectorEnv smaclite/MMM2-v0 x 3: map_name='MMM2', max_cycles=50>"
    _, infos = vec.reset()
    single.reset(seed=5)
    np.testing.assert_array_equal(vec.render(1), single.render())
    rng = np.random.default_rng(0)
    for _ in range(12):
        _, _, _, _, infos = vec.step(legal(infos, rng))
    clone = pickle.loads(pickle.dumps(vec))
    for _ in range(45):  # auto-resets included: the keys and generators travel with it
        actions = legal(infos, rng)
        a, b = vec.step(actions), clone.step(actions)
        infos = a[4]
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(a[4]["battle_won"], b[4]["battle_won"])
    np.testing.assert_array_equal(vec.render(2), clone.render(2))
    assert vec.observation_space.contains(a[0]) and vec.state_space.contains(vec.state())


@settings(max_examples=12, deadline=None, derandomize=True, database=None)
@given(
    map_name=st.sampled_from(MAPS),
    num_envs=st.integers(1, 4),
    seed=st.integers(0, 2**31 - 1),
    only_positive=st.booleans(),
    last_action=st.booleans(),
    limit=st.integers(3, 30),
)
def test_random_configurations_play_like_single_envs(map_name, num_envs, seed, only_positive, last_action, limit):
    params = dict(
        map_name=map_name, reward_only_positive=only_positive, state_last_action=last_action, max_cycles=limit
    )
    assert_plays_like_single_envs(
        lambda n: smaclite_v0.vector_env(n, **params), lambda: smaclite_v0.parallel_env(**params), num_envs, seed, 24
    )


@pytest.mark.parametrize("map_name", ["2s3z", "MMM2", "3s_vs_5z"])
def test_a_volley_on_one_target_takes_what_the_general_damage_takes(map_name):
    """Volleys without splash take the per-shot path of the battle: the same shields, hit points, last hits
    and deaths as the general path over a mask of the units (armour, shields, bonuses, double attacks)."""
    from troupe_envs.smaclite import combat

    rng = np.random.default_rng(7)
    b = troupe_envs.make_vec(f"smaclite/{map_name}-v0", 64, seed=0)._game.battle
    b.hp[:] = rng.uniform(0.5, 1.0, b.hp.shape) * b.hp_max * rng.integers(1, 4, b.hp.shape) / 3
    b.shield[:] = np.where(rng.random(b.shield.shape) < 0.5, 0.0, rng.uniform(0, 1, b.shield.shape) * b.shield_max)
    copies = np.arange(64)
    attacker = rng.choice(np.flatnonzero(~b.healer), 64)
    target = np.array([rng.choice(np.flatnonzero(b.opponent[a])) for a in attacker])
    b.clock = 3.5
    before = {k: getattr(b, k).copy() for k in ("hp", "shield", "last_hit", "alive")}
    combat._hit(b, copies, attacker, target)
    per_shot = {k: getattr(b, k).copy() for k in before}
    for k, v in before.items():
        getattr(b, k)[:] = v
    victims = np.zeros((64, b.n_units), bool)
    victims[copies, target] = True
    combat.damage(b, copies, attacker, victims)
    for k in before:
        np.testing.assert_array_equal(per_shot[k], getattr(b, k), err_msg=k)
    assert not per_shot["alive"].all() and (per_shot["hp"] != before["hp"]).any()  # kills and hits happened


def test_the_fallen_stop_colliding_from_the_next_tick():
    vec = troupe_envs.make_vec("smaclite/3m-v0", 4, seed=0)
    vec.reset(seed=0)
    b = vec._game.battle
    pair = b.pairs.index
    assert b.solid_pairs[:, pair[0, 1]].all()
    b.kill(np.array([2]), np.array([0]))
    vec._game.observer.look()  # the masks of the dead agent
    vec.step(np.where(b.alive[:, :3], 1, 0))  # everybody alive stops
    assert not b.solid_pairs[2, pair[0, 1:]].any()
    assert b.solid_pairs[[0, 1, 3], pair[0, 1]].all() and b.solid_pairs[2, pair[1, 2]]
