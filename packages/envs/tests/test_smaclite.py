"""SMAC-lite: API, SMAC's spaces, combat rules at known states, observations, reward, scripted play."""

import json
import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, parallel_api_test, parallel_seed_test, render_test, state_test

import troupe_envs
from troupe_envs import smaclite_v0
from troupe_envs.smaclite import MapError, load_map
from troupe_envs.smaclite.battle import ATTACK, DT, IDLE, TICKS_PER_STEP

SMAC_TASKS = troupe_envs.tasks("smaclite")


def env_with(map_data, tmp_path, **kw):
    path = tmp_path / "custom.json"
    path.write_text(json.dumps(map_data))
    return troupe_envs.smaclite_v0.parallel_env(map_name=str(path), **kw)


def duel(tmp_path, ally, enemy, distance=3.0, **kw):
    """One ally against one enemy ``distance`` apart (centre to centre), on open ground."""
    data = {
        "name": "duel",
        "size": [32, 32],
        "time_limit": 100,
        "allies": [{"unit": ally, "at": [10, 16]}],
        "enemies": [{"unit": enemy, "at": [10 + distance, 16]}],
    }
    env = env_with(data, tmp_path, **kw)
    env.reset(seed=0)
    return env


# ------------------------------------------------------------ PettingZoo
# PettingZoo's tests sample actions without reading masks from infos: masked ones then stop the unit
LENIENT = {"unavailable_actions": "stop"}


@pytest.mark.parametrize("task_id", SMAC_TASKS)
def test_parallel_api_seed_render(task_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(troupe_envs.make(task_id, **LENIENT), num_cycles=60)
    parallel_seed_test(lambda: troupe_envs.make(task_id, **LENIENT), num_cycles=60)
    frame = troupe_envs.make(task_id, render_mode="rgb_array")
    frame.reset(seed=0)
    img = frame.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0


@pytest.mark.parametrize("task_id", ["smaclite/3m-v0", "smaclite/MMM2-v0"])
def test_aec_render_state_and_max_cycles(task_id):
    api_test(troupe_envs.make_aec(task_id, **LENIENT), num_cycles=60)
    render_test(lambda render_mode=None: troupe_envs.make_aec(task_id, render_mode=render_mode, **LENIENT))
    state_test(troupe_envs.make_aec(task_id, **LENIENT), troupe_envs.make(task_id, **LENIENT))


def test_max_cycles():
    class Lenient:
        @staticmethod
        def parallel_env(**kw):
            return smaclite_v0.parallel_env(**kw, **LENIENT)

        @staticmethod
        def env(**kw):
            return smaclite_v0.env(**kw, **LENIENT)

    max_cycles_test(Lenient)


def test_unavailable_actions_stop_when_asked():
    env = troupe_envs.make("smaclite/3m-v0", **LENIENT)
    _, infos = env.reset(seed=0)
    assert infos["agent_0"]["action_mask"][6] == 0  # the enemies start out of range
    env.step({"agent_0": 6, "agent_1": 1, "agent_2": 1})
    assert env.last_actions[0] == 1
    with pytest.raises(ValueError, match="'raise' or 'stop'"):
        troupe_envs.make("smaclite/3m-v0", unavailable_actions="ignore")


@pytest.mark.parametrize(
    "name, n_agents, obs, state, actions, limit",
    [
        ("3m", 3, 30, 48, 9, 60),
        ("8m", 8, 80, 168, 14, 120),
        ("2s3z", 5, 80, 120, 11, 120),
        ("3s5z", 8, 128, 216, 14, 150),
        ("1c3s5z", 9, 162, 270, 15, 180),
        ("2s_vs_1sc", 2, 17, 27, 7, 300),
        ("3s_vs_5z", 3, 48, 68, 11, 250),
        ("corridor", 6, 156, 282, 30, 400),
        ("MMM2", 10, 176, 322, 18, 180),
    ],
)
def test_spaces_equal_smacs(name, n_agents, obs, state, actions, limit):
    env = troupe_envs.make(f"smaclite/{name}-v0")
    assert len(env.possible_agents) == n_agents and env.max_cycles == limit
    a = env.possible_agents[0]
    assert env.observation_space(a).shape == (obs,)
    assert env.state_space.shape == (state,)
    assert env.action_space(a).n == actions
    assert troupe_envs.make(f"smaclite/{name}-v0", state_last_action=False).state_space.shape == (
        state - n_agents * actions,
    )


# ------------------------------------------------------------ combat rules
def test_damage_with_armour_and_shields(tmp_path):
    env = duel(tmp_path, "marine", "zealot", distance=3.0)  # in range of the marine (5), not of the zealot
    b = env.battle
    b._damage(0, 1)  # marine 6 -> zealot: shields take it all
    assert (b.shield[1], b.hp[1]) == (44.0, 100.0)
    b.shield[1] = 3.0
    b._damage(0, 1)  # 3 absorbed, the other 3 reduced by armour 1
    assert (b.shield[1], b.hp[1]) == (0.0, 98.0)
    b._damage(0, 1)  # no shields: 6 - 1
    assert b.hp[1] == 93.0
    b._damage(1, 0)  # zealot: 2 x 8 on a marine (armour 0)
    assert b.hp[0] == 45.0 - 16.0

    env = duel(tmp_path, "stalker", "marauder")
    b = env.battle
    b._damage(0, 1)  # stalker 13 + 5 vs armoured, minus armour 1
    assert b.hp[1] == 125 - 17
    b._damage(1, 0)  # marauder 10 + 10 vs armoured stalker: shields first, no armour on shields
    assert (b.shield[0], b.hp[0]) == (60.0, 80.0)


def test_weapon_cooldown_paces_the_shots(tmp_path):
    env = duel(tmp_path, "marine", "zealot", distance=4.0)
    b = env.battle
    b.speed[1] = 0.0  # the zealot stands still
    b.mobile[1] = False
    b.command[1] = IDLE
    shots = []
    for _ in range(3):  # 1.5 s of game time: shots at 0, 0.61, 1.22 s
        env.step({"agent_0": 7 - 1})  # attack enemy 0 (action 6)
        shots.append(150 - (b.shield[1] + b.hp[1]))
    assert shots == [6.0, 12.0, 18.0] or shots == [12.0, 12.0, 18.0]
    assert shots[-1] == 18.0  # three shots in 24 ticks: cooldown 0.61 s = about 10 ticks
    assert 0 < b.cooldown[0] <= 0.61


def test_units_walk_into_range_then_fire(tmp_path):
    env = duel(tmp_path, "zealot", "marine", distance=8.0)
    b = env.battle
    b.speed[1], b.mobile[1], b.command[1] = 0.0, False, IDLE
    _, _, _, _, infos = env.step({"agent_0": 1})  # stop: the marine (range 5) shoots the idle zealot
    assert infos["agent_0"]["action_mask"][6] == 0  # 8 away: out of SMAC's attack range 6
    env.step({"agent_0": 4})  # east
    _, _, _, _, infos = env.step({"agent_0": 4})
    assert infos["agent_0"]["action_mask"][6] == 1
    before = b.hp[1]
    for _ in range(4):
        env.step({"agent_0": 6})
    assert b.command[0] == ATTACK and b.hp[1] < before  # the zealot closed in and hit
    assert np.linalg.norm(b.pos[0] - b.pos[1]) <= b.radius[0] + b.radius[1] + 0.1 + 0.05


def test_colossus_line_splash(tmp_path):
    data = {
        "name": "splash",
        "size": [32, 32],
        "time_limit": 50,
        "allies": [{"unit": "colossus", "at": [10, 16]}],
        "enemies": [
            {"unit": "zealot", "at": [15, 16]},
            {"unit": "zealot", "at": [15, 17.2]},
            {"unit": "zealot", "at": [15, 20]},
        ],
    }
    env = env_with(data, tmp_path)
    env.reset(seed=0)
    b = env.battle
    b._fire([0])  # no target yet: nothing happens
    assert b.shield[1:].tolist() == [50.0, 50.0, 50.0]
    b.target[0] = 1
    b._fire([0])
    # 2 x (10 + 5 vs light): the target and its neighbour on the line lose 30 shields, the far one none
    assert b.shield[1:].tolist() == [20.0, 20.0, 50.0]


def test_medivac_heals_and_spends_energy(tmp_path):
    data = {
        "name": "heal",
        "size": [32, 32],
        "time_limit": 50,
        "allies": [{"unit": "medivac", "at": [10, 16]}, {"unit": "marine", "at": [11.5, 16]}],
        "enemies": [{"unit": "marine", "at": [30, 30]}, {"unit": "marine", "at": [30, 2]}],
    }
    env = env_with(data, tmp_path)  # 2 enemies: actions 6 and 7 (heal allies 0 and 1 for the medivac)
    env.reset(seed=0)
    b = env.battle
    b.command[2:], b.speed[2:], b.mobile[2:] = IDLE, 0.0, False  # the enemies stay away
    b.hp[1] = 20.0
    masks = env.battle.action_masks()
    assert masks[0, 6 + 1] == 1 and masks[0, 6] == 0  # heal the marine, not itself
    env.step({"agent_0": 7, "agent_1": 1})
    healed = 12.6 * DT * TICKS_PER_STEP
    assert b.hp[1] == pytest.approx(20.0 + healed)
    assert b.energy[0] == pytest.approx(50 - healed / 3 + 0.7875 * DT * TICKS_PER_STEP)


def test_shields_regenerate_after_ten_seconds(tmp_path):
    env = duel(tmp_path, "stalker", "marine", distance=20.0)
    b = env.battle
    b.command[1], b.speed[1], b.mobile[1] = IDLE, 0.0, False
    b.shield[0] = 10.0
    b.last_hit[0] = b.time
    for _ in range(19):  # 9.5 s: no regeneration yet
        env.step({"agent_0": 1})
    assert b.shield[0] == 10.0
    for _ in range(2):
        env.step({"agent_0": 1})
    assert 10.0 < b.shield[0] <= 10.0 + 2.0 * 1.0


def test_death_masks_and_termination(tmp_path):
    env = troupe_envs.make("smaclite/3m-v0")
    env.reset(seed=0)
    b = env.battle
    b.hp[0] = 0.01
    b._damage(3, 0)
    assert not b.alive[0]
    b.hp[3] = 0.01
    b._damage(1, 3)
    b.action_masks()  # as after a step
    obs, rewards, terms, truncs, infos = env.step({"agent_0": 0, "agent_1": 1, "agent_2": 1})
    assert infos["agent_0"]["action_mask"].tolist() == [1] + [0] * 8  # dead: only no-op
    assert not obs["agent_0"].any()
    assert infos["agent_1"]["action_mask"][6] == 0  # enemy 0 is dead
    with pytest.raises(ValueError, match=r"agent_0.*dead and may only take 0"):
        env.step({"agent_0": 1, "agent_1": 1, "agent_2": 1})
    with pytest.raises(ValueError, match="enemy 0 is dead or out of range"):
        env.step({"agent_0": 0, "agent_1": 6, "agent_2": 1})
    b.hp[4:], b.alive[4:] = 0.0, False  # the other enemies fall
    _, rewards, terms, truncs, infos = env.step({"agent_0": 0, "agent_1": 1, "agent_2": 1})
    assert all(terms.values()) and not any(truncs.values()) and infos["agent_1"]["battle_won"]
    assert env.agents == [] and rewards["agent_1"] > 0


def test_time_limit_truncates_without_a_win():
    env = troupe_envs.make("smaclite/2s_vs_1sc-v0", max_cycles=5)
    _, infos = env.reset(seed=0)
    for _ in range(5):
        _, _, terms, truncs, infos = env.step(dict.fromkeys(env.agents, 1))
    assert all(truncs.values()) and not any(terms.values()) and not infos["agent_0"]["battle_won"]


def test_units_never_overlap_or_leave_open_ground():
    for task in ("smaclite/8m-v0", "smaclite/corridor-v0", "smaclite/3s5z-v0"):
        env = troupe_envs.make(task)
        rng = np.random.default_rng(1)
        _, infos = env.reset(seed=1)
        worst = 0.0
        for _ in range(150):
            if not env.agents:
                _, infos = env.reset()
            acts = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
            _, _, _, _, infos = env.step(acts)
            b = env.battle
            solid = np.flatnonzero(b.alive & b.ground)
            d = np.linalg.norm(b.pos[solid, None] - b.pos[None, solid], axis=-1)
            overlap = (b.radius[solid, None] + b.radius[None, solid] - d)[np.triu_indices(len(solid), 1)]
            worst = max(worst, overlap.max(initial=0.0))
            assert b._open(b.pos[solid]).all()
        # a crowd may press up to a third of the smallest pair of radii (0.75) for a tick, never more
        assert worst < 0.25, (task, worst)


# ---------------------------------------------------------- observations
@pytest.mark.parametrize("task", ["smaclite/corridor-v0", "smaclite/3s5z-v0", "smaclite/2s_vs_1sc-v0"])
def test_move_masks_are_the_open_ground_half_a_move_away(task):
    """At the map's edges, beside walls and on cell borders: a move is allowed where SMAC's probe point is open."""
    env = troupe_envs.make(task)
    env.reset(seed=0)
    b = env.battle
    nA, (h, w) = b.n_agents, b.pathable.shape
    rng = np.random.default_rng(0)
    probes = np.array([[0, 1], [0, -1], [1, 0], [-1, 0]])  # north, south, east, west: one unit (half a move)
    for _ in range(40):
        # anywhere on the map, often exactly on a cell border or a unit from the edge
        spots = rng.uniform(0, [w, h], (nA, 2))
        on_border = rng.random((nA, 2)) < 0.3
        spots[on_border] = np.round(spots[on_border])
        spots[rng.random(nA) < 0.2, 0] = rng.choice([0.0, 0.5, 1.0, w - 1.0, w - 0.5, w])
        b.pos[:nA] = spots
        masks = b.action_masks()
        expected = b._open(spots[:, None, :] + probes)
        np.testing.assert_array_equal(masks[:, 2:6].astype(bool), expected)


def test_observation_and_state_at_a_known_state():
    env = troupe_envs.make("smaclite/3m-v0")
    env.reset(seed=0)
    b = env.battle
    b.pos[:] = [[10, 16], [12, 16], [25, 16], [14, 19], [30, 30], [10, 2]]
    b.hp[1], b.hp[3] = 22.5, 9.0
    b.cooldown[0] = 0.305
    b._measure()
    b.action_masks()
    obs = b.observe()[0]
    assert obs[:4].tolist() == [1, 1, 1, 1]
    # enemies: 0 at (14, 19): distance 5, attackable; 1 and 2 out of sight
    np.testing.assert_allclose(obs[4:9], [1, 5 / 9, 4 / 9, 3 / 9, 9 / 45], rtol=1e-6)
    assert not obs[9:19].any()
    # allies: agent 1 at (12, 16) visible, agent 2 at (25, 16) out of sight
    np.testing.assert_allclose(obs[19:24], [1, 2 / 9, 2 / 9, 0, 0.5], rtol=1e-6)
    assert not obs[24:29].any()
    assert obs[29] == 1.0  # own health
    env.last_actions[:] = [6, 1, 4]
    state = env.state()
    np.testing.assert_allclose(state[:4], [1.0, 0.5, (10 - 16) / 32, 0], rtol=1e-6)  # hp, cooldown, x, y
    np.testing.assert_allclose(state[12:15], [0.2, (14 - 16) / 32, (19 - 16) / 32], rtol=1e-6)
    last = state[21:].reshape(3, 9)
    assert last.argmax(axis=1).tolist() == [6, 1, 4] and last.sum() == 3


# ----------------------------------------------------------------- reward
def focus_fire(env, infos):
    """Everyone attacks the weakest enemy in range, or walks east towards them."""
    b = env.battle
    health = b.hp[b.n_agents :] + b.shield[b.n_agents :]
    actions = {}
    for a in env.agents:
        mask = infos[a]["action_mask"]
        targets = np.flatnonzero(mask[6:])
        if mask[0]:
            actions[a] = 0
        elif targets.size:
            actions[a] = 6 + int(targets[np.argmin(health[targets])])
        else:
            actions[a] = 4 if mask[4] else 1
    return actions


def play(task, policy, episodes=10):
    env = troupe_envs.make(task)
    wins, returns = 0, []
    for ep in range(episodes):
        _, infos = env.reset(seed=ep)
        total = 0.0
        while env.agents:
            _, rewards, _, _, infos = env.step(policy(env, infos))
            assert all(r >= 0 for r in rewards.values())  # positive only, SMAC's default
            total += rewards["agent_0"]
        wins += infos["agent_0"]["battle_won"]
        returns.append(total)
    return wins / episodes, returns


def test_focus_fire_wins_3m_and_standing_still_loses():
    win_rate, returns = play("smaclite/3m-v0", focus_fire)
    assert win_rate >= 0.8
    assert max(returns) == pytest.approx(20.0)  # a full win is worth SMAC's 20
    stand = lambda env, infos: {a: 0 if infos[a]["action_mask"][0] else 1 for a in env.agents}  # noqa: E731
    assert play("smaclite/3m-v0", stand)[0] <= 0.4
    assert play("smaclite/8m-v0", stand)[0] == 0.0


def test_same_seed_same_battle():
    def run(seed):
        env = troupe_envs.make("smaclite/2s3z-v0")
        _, infos = env.reset(seed=seed)
        trace = []
        while env.agents:
            _, rewards, _, _, infos = env.step(focus_fire(env, infos))
            trace.append(rewards["agent_0"])
        return trace, env.battle.pos.copy()

    (a, pa), (b, pb) = run(3), run(3)
    assert a == b and np.array_equal(pa, pb)


# ------------------------------------------------------------------ maps
def test_map_files_are_checked(tmp_path):
    with pytest.raises(MapError, match="unknown map 'nope'"):
        load_map("nope")
    bad = {
        "name": "x",
        "size": [8, 8],
        "time_limit": 10,
        "allies": [{"unit": "tank", "at": [2, 2]}],
        "enemies": [{"unit": "marine", "at": [6, 6]}],
    }
    with pytest.raises(MapError, match="unknown unit 'tank'"):
        env_with(bad, tmp_path)
    bad["allies"][0]["unit"] = "marine"
    bad["terrain"] = ["########"] * 8
    with pytest.raises(MapError, match="outside the open ground"):
        env_with(bad, tmp_path)
    with pytest.raises(TypeError, match="unknown parameter 'mapname'"):
        troupe_envs.make("smaclite/3m-v0", mapname="8m")


def test_a_users_own_map(tmp_path):
    data = {
        "name": "2v3",
        "size": [20, 20],
        "time_limit": 30,
        "unit_types": ["marauder", "marine"],
        "allies": [{"unit": "marauder", "count": 2, "at": [5, 10]}],
        "enemies": [{"unit": "marine", "count": 3, "at": [15, 10]}],
    }
    env = env_with(data, tmp_path)
    env.reset(seed=0)
    # enemies 3 x (5 + 2 types), ally 1 x (5 + 2), own 1 + 2, moves 4
    assert env.observation_space("agent_0").shape == (4 + 21 + 7 + 3,)
    assert env.max_cycles == 30 and env.action_space("agent_1").n == 9


def test_kiting_beats_a_zealot_that_wins_a_stand_up_fight(tmp_path):
    from troupe_envs.smaclite.battle import DIRECTIONS

    def fight(policy):
        env = duel(tmp_path, "stalker", "zealot", distance=6.0)
        _, infos = env.reset(seed=0)
        while env.agents:
            _, _, _, _, infos = env.step({"agent_0": policy(env, infos["agent_0"]["action_mask"])})
        return infos["agent_0"]["battle_won"]

    def stand(env, mask):
        return 6 if mask[6] else 1

    def kite(env, mask):  # fire when the weapon is ready, otherwise step away from the zealot
        b = env.battle
        if b.cooldown[0] <= 0 and mask[6]:
            return 6
        moves = [a for a in range(2, 6) if mask[a]]
        landing = [np.clip(b.pos[0] + 2 * DIRECTIONS[a - 2], 1, 31) for a in moves]
        return moves[int(np.argmax([np.linalg.norm(p - b.pos[1]) for p in landing]))]

    assert not fight(stand)  # 160 hit points and shields against the zealot's 16 a volley
    assert fight(kite)  # faster (4.13 against 3.15) and out of reach between shots


def test_banelings_burst_on_contact(tmp_path):
    data = {
        "name": "burst",
        "size": [32, 32],
        "time_limit": 50,
        "allies": [
            {"unit": "marine", "at": [10, 16]},
            {"unit": "marine", "at": [10, 17]},
            {"unit": "marine", "at": [10, 22]},
        ],
        "enemies": [{"unit": "baneling", "at": [14, 16.5]}],
    }
    env = env_with(data, tmp_path)
    env.reset(seed=0)
    b = env.battle
    b.cooldown[:3] = 1e9  # the marines hold their fire
    while env.agents and b.alive[3]:
        env.step({a: 1 for a in env.agents})
    # it reached them and burst: 16 + 19 against light to every marine within 2.2, and died
    assert b.hp[:2].tolist() == [10.0, 10.0] and b.hp[2] == 45.0 and not b.alive[3]
