"""The battle simulation: unit discs that move, collide, shoot, heal and die, 16 game ticks per second.

Every unit keeps a command: ``IDLE`` (stands, and fires at an opponent that is
already within its weapon range), ``MOVE`` (walks to a point), ``ATTACK``
(walks into range of one target and fires whenever its weapon is ready),
``ATTACK_MOVE`` (the enemy AI: walks to a point and attacks the nearest
opponent it sees on the way) or ``HEAL`` (medivacs).  A tick of ``1/16`` s
picks targets, fires the weapons that are ready (in a random order drawn from
the env's generator, so simultaneous kills resolve fairly), heals, moves the
units and pushes overlapping ground units apart; an env step is 8 ticks.

Damage follows StarCraft II: a hit does ``damage + bonus`` (bonus against the
target's attribute), shields absorb it first, what reaches hit points is
reduced by armour (to at least 0.5); shields regenerate after 10 s without
damage.  Colossi hit every opponent on a line through the target; banelings
burst on contact and die.
"""

from __future__ import annotations

import functools

import numpy as np

from troupe_envs.smaclite.maps import MapSpec
from troupe_envs.smaclite.units import (
    MEDIVAC_ENERGY_REGEN,
    MEDIVAC_HEAL_COST,
    MEDIVAC_HEAL_RATE,
    SHIELD_REGEN_DELAY,
    SHIELD_REGEN_RATE,
    UNIT_TYPES,
)

IDLE, MOVE, ATTACK, ATTACK_MOVE, HEAL = range(5)
TICKS_PER_STEP = 8
DT = 1.0 / 16.0
MOVE_AMOUNT = 2.0
SIGHT_RANGE = 9.0
SHOOT_RANGE = 6.0  # SMAC's range for the attack actions (centre to centre)
CROWDED = 0.1  # an overlap this deep gets another separation pass in the same tick ...
MAX_PASSES = 4  # ... up to this many
TOUCH = 0.05  # units closer than this (edge to edge) are in contact: a step does not press into them
DIRECTIONS = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]])  # north, south, east, west


FIELD_RES = 4  # clearance samples per map unit


def clearance_field(pathable: np.ndarray) -> np.ndarray:
    """Distance from each sample point (``1/FIELD_RES`` apart) to the nearest wall cell (0 inside walls)."""
    h, w = pathable.shape
    ys, xs = np.nonzero(~pathable)
    py = (np.arange(h * FIELD_RES) + 0.5) / FIELD_RES
    px = (np.arange(w * FIELD_RES) + 0.5) / FIELD_RES
    field = np.full((len(py), len(px)), np.inf)
    for start in range(0, len(ys), 256):  # nearest point of each wall square, in chunks
        cy, cx = ys[start : start + 256], xs[start : start + 256]
        dy = np.maximum(np.maximum(cy[:, None] - py[None, :], py[None, :] - (cy[:, None] + 1)), 0.0)
        dx = np.maximum(np.maximum(cx[:, None] - px[None, :], px[None, :] - (cx[:, None] + 1)), 0.0)
        d = np.sqrt(dy[:, :, None] ** 2 + dx[:, None, :] ** 2).min(axis=0)
        np.minimum(field, d, out=field)
    return field


@functools.lru_cache(maxsize=32)
def _cached_clearance(pathable: bytes, shape: tuple[int, int]) -> np.ndarray:
    field = clearance_field(np.frombuffer(pathable, bool).reshape(shape))
    field.setflags(write=False)
    return field


class Battle:
    """The units of one map: ``[unit]`` arrays, allies first (they are the agents), then enemies."""

    def __init__(self, spec: MapSpec) -> None:
        self.spec = spec
        types = [UNIT_TYPES[u] for u in (*spec.allies, *spec.enemies)]
        self.types = types
        self.n_agents, self.n_enemies = spec.n_agents, spec.n_enemies
        U = len(types)
        self.n_units = U
        self.team = np.array([0] * self.n_agents + [1] * self.n_enemies)
        col = lambda name: np.array([getattr(t, name) for t in types], np.float64)  # noqa: E731
        self.hp_max, self.shield_max, self.armor = col("hp"), col("shield"), col("armor")
        self.damage, self.bonus, self.attacks = col("damage"), col("bonus"), col("attacks")
        self.cooldown_max, self.weapon_range = col("cooldown"), col("range")
        self.speed, self.radius = col("speed"), col("radius")
        self.energy_max, self.start_energy = col("energy"), col("start_energy")
        self.splash_radius = col("splash_radius")
        self.healer = np.array([t.healer for t in types])
        self.flying = np.array([t.flying for t in types])
        self.static = self.speed <= 0
        self.biological = np.array(["biological" in t.attributes for t in types])
        self.line_splash = np.array([t.splash == "line" for t in types])
        self.burst = np.array([t.splash == "burst" for t in types])
        # bonus_vs[i, j]: whether attacker i's bonus applies to target j
        self.bonus_vs = np.array([[bool(a.bonus_vs) and a.bonus_vs in b.attributes for b in types] for a in types])
        self.hit_damage = self.damage[:, None] + self.bonus[:, None] * self.bonus_vs  # [attacker, target]
        self.opponent = self.team[:, None] != self.team[None, :]
        self.ground = ~self.flying
        self.pair_radius = self.radius[:, None] + self.radius[None, :]
        weight = np.where(self.static, 0.0, 1.0)
        # how much of an overlap unit i gives way to unit j: half, all of it against a static unit
        self.give_way = weight[:, None] / np.maximum(weight[:, None] + weight[None, :], 1e-9)
        self.attack_point = spec.ally_pos.mean(axis=0)
        self.pathable = spec.pathable
        self.walls = not spec.pathable.all()
        self.clearance = _cached_clearance(spec.pathable.tobytes(), spec.pathable.shape) if self.walls else None
        self.mobile = ~self.static
        self.rows = np.arange(U)
        self.flat_rows = self.rows * U
        self.any_healer = bool(self.healer.any())
        self.any_shield = bool((self.shield_max > 0).any())
        same_team = ~self.opponent
        np.fill_diagonal(same_team, False)
        self.heal_pairs = same_team & self.biological[None, :]  # [medivac, ally it may heal]
        self.upper = np.array([spec.width, spec.height]) - self.radius[:, None]
        self.reset()

    # ------------------------------------------------------------------ reset
    def reset(self) -> None:
        """The map's start (it draws nothing: a battle's randomness is the order of each tick's volleys)."""
        spec = self.spec
        self.pos = np.concatenate([spec.ally_pos, spec.enemy_pos]).copy()
        self.hp = self.hp_max.copy()
        self.shield = self.shield_max.copy()
        self.energy = self.start_energy.copy()
        self.cooldown = np.zeros(self.n_units)
        self.alive = np.ones(self.n_units, bool)
        self.last_hit = np.full(self.n_units, -np.inf)
        self.time = 0.0
        self.command = np.full(self.n_units, IDLE)
        self.command[self.n_agents :] = ATTACK_MOVE
        self.target = np.full(self.n_units, -1)
        self.point = np.repeat(self.attack_point[None], self.n_units, axis=0)
        self._update_solid()
        self._overlapping = True
        for _ in range(10):
            self._separate(moved=True)
        self._measure()

    def _update_solid(self) -> None:
        """Pairs of distinct live ground units (the ones that collide); kept until a unit dies."""
        solid = self.alive & self.ground
        self.solid_pairs = solid[:, None] & solid[None, :]
        np.fill_diagonal(self.solid_pairs, False)

    # ---------------------------------------------------------------- orders
    def order(self, agent: int, action: int) -> None:
        """Agent ``agent`` takes SMAC action ``action`` (checked by the env against the mask)."""
        if action == 0 or not self.alive[agent]:
            return
        if action == 1:
            self.command[agent], self.target[agent] = IDLE, -1
        elif action < 6:
            self.command[agent], self.target[agent] = MOVE, -1
            self.point[agent] = self.pos[agent] + MOVE_AMOUNT * DIRECTIONS[action - 2]
        elif self.healer[agent]:
            self.command[agent], self.target[agent] = HEAL, action - 6
        else:
            self.command[agent], self.target[agent] = ATTACK, self.n_agents + action - 6

    def can_move_all(self) -> np.ndarray:
        """Whether the point half a move away is open ground: ``[unit, direction]`` (SMAC's move feasibility)."""
        probe = self.pos[:, None, :] + DIRECTIONS[None] * (MOVE_AMOUNT / 2)
        return self._open(probe)

    def _open(self, points: np.ndarray) -> np.ndarray:
        x, y = points[..., 0], points[..., 1]
        h, w = self.pathable.shape
        inside = (x >= 0) & (y >= 0) & (x < self.spec.width) & (y < self.spec.height)
        xi = np.clip(x.astype(int), 0, w - 1)
        yi = np.clip(y.astype(int), 0, h - 1)
        return inside & self.pathable[yi, xi]

    # ------------------------------------------------------------------ ticks
    def run_step(self, rng: np.random.Generator) -> None:
        """The ticks of one env step (fewer once a side has no units left); ``rng`` orders the volleys."""
        for _ in range(TICKS_PER_STEP):
            if not (self.alive[: self.n_agents].any() and self.alive[self.n_agents :].any()):
                break
            self._tick(rng)

    def _measure(self) -> None:
        """Pairwise offsets and centre distances of the current positions (reused until units move)."""
        self.diff = self.pos[None, :, :] - self.pos[:, None, :]  # [i, j] = pos_j - pos_i
        self.dist = np.sqrt(np.einsum("ijk,ijk->ij", self.diff, self.diff))
        self.edge = self.dist - self.pair_radius

    def _tick(self, rng: np.random.Generator) -> None:
        alive = self.alive
        dist, edge = self.dist, self.edge
        self._choose_targets(dist, edge)
        target = self.target
        has_target = alive & (target >= 0)
        t = np.where(has_target, target, 0)
        edge_t = edge.take(self.flat_rows + t)
        in_range = has_target & (edge_t <= self.weapon_range)
        if self.any_healer:
            medics = np.flatnonzero(in_range & self.healer)
            if medics.size:
                self._heal(medics)
            shooters = np.flatnonzero(in_range & ~self.healer & (self.cooldown <= 0))
        else:
            shooters = np.flatnonzero(in_range & (self.cooldown <= 0))
        if shooters.size:
            self._fire(shooters, rng)
            alive = self.alive

        # where each unit walks this tick: after its target, or to its point
        command = self.command
        chase = alive & has_target & ~in_range & (command != IDLE)
        to_point = alive & ~has_target & ((command == MOVE) | (command == ATTACK_MOVE))
        walking = (chase | to_point) & self.mobile
        moved = bool(walking.any())
        if moved:
            goal = np.where(chase[:, None], self.pos[t], self.point)
            self._walk(walking, goal, chase, edge_t)
        self._separate(moved)

        np.maximum(self.cooldown - DT, 0.0, out=self.cooldown)
        if self.any_shield:
            regen = (self.time - self.last_hit >= SHIELD_REGEN_DELAY) & alive
            np.minimum(self.shield + SHIELD_REGEN_RATE * DT * regen, self.shield_max, out=self.shield)
        if self.any_healer:
            np.minimum(
                self.energy + MEDIVAC_ENERGY_REGEN * DT * (self.energy_max > 0), self.energy_max, out=self.energy
            )
        self.time += DT

    def _choose_targets(self, dist: np.ndarray, edge: np.ndarray) -> None:
        """Drop lapsed targets and pick new ones for idle and attack-moving units (and idle medivacs)."""
        alive, command, target = self.alive, self.command, self.target
        has = target >= 0
        if has.any():
            t = np.where(has, target, 0)
            flat = self.flat_rows + t  # (unit, its target) in the flattened pair matrices
            lapsed = ~alive[t]
            lapsed |= (command == ATTACK_MOVE) & (dist.take(flat) > SIGHT_RANGE)
            lapsed |= (command == IDLE) & (edge.take(flat) > self.weapon_range)  # idle units do not chase
            if self.any_healer:
                lapsed |= self.healer & (self.hp[t] >= self.hp_max[t])
            lapsed &= has
            if lapsed.any():
                target[lapsed] = -1
                command[lapsed & ((command == ATTACK) | (command == HEAL))] = IDLE
        need = alive & (target < 0) & ((command == IDLE) | (command == ATTACK_MOVE))
        if not need.any():
            return
        rows = np.flatnonzero(need)
        # attack-move: the nearest opponent in sight; idle: the nearest one already within weapon range;
        # medivacs: the nearest damaged biological ally within reach
        seeking = (command[rows] == ATTACK_MOVE) & ~self.healer[rows]
        reach = np.where(seeking[:, None], dist[rows] <= SIGHT_RANGE, edge[rows] <= self.weapon_range[rows, None])
        candidates = self.opponent[rows]
        if self.any_healer:
            damaged = self.heal_pairs[rows] & (self.hp < self.hp_max)[None, :]
            candidates = np.where(self.healer[rows, None], damaged, candidates)
        d = np.where(candidates & reach & alive[None, :], dist[rows], np.inf)
        target[rows] = np.where(d.min(axis=1) < np.inf, d.argmin(axis=1), -1)

    def _fire(self, shooters: np.ndarray, rng: np.random.Generator) -> None:
        """The ready units in ``shooters`` fire at their targets, in an order drawn from ``rng``."""
        for a in rng.permutation(shooters):
            t = self.target[a]
            if t < 0 or not (self.alive[a] and self.alive[t]):
                continue  # killed earlier in this tick, or the target is already dead
            if self.burst[a]:
                d = np.sqrt(((self.pos - self.pos[a]) ** 2).sum(-1)) - self.radius
                hit = np.flatnonzero(self.opponent[a] & self.alive & (d <= self.splash_radius[a]))
                for j in hit:
                    self._damage(a, j)
                self.hp[a], self.alive[a] = 0.0, False
                self._update_solid()
                continue
            self._damage(a, t)
            if self.line_splash[a]:
                axis = self.pos[t] - self.pos[a]
                axis /= max(np.linalg.norm(axis), 1e-9)
                rel = self.pos - self.pos[t]
                along = rel @ axis
                across = rel @ np.array([-axis[1], axis[0]])
                near = (np.abs(across) <= self.splash_radius[a] + self.radius) & (np.abs(along) <= self.radius + 0.3)
                for j in np.flatnonzero(near & self.opponent[a] & self.alive):
                    if j != t:
                        self._damage(a, j)
            self.cooldown[a] = self.cooldown_max[a]

    def _damage(self, attacker: int, unit: int) -> None:
        per_hit = self.hit_damage[attacker, unit]
        for _ in range(int(self.attacks[attacker])):
            absorbed = min(self.shield[unit], per_hit)
            self.shield[unit] -= absorbed
            rest = per_hit - absorbed
            if rest > 0:  # what the shields do not stop, armour reduces (a full hit by at least 0.5)
                self.hp[unit] -= max(rest - self.armor[unit], 0.5 if absorbed == 0 else 0.0)
        self.last_hit[unit] = self.time
        if self.hp[unit] <= 0:
            self.hp[unit], self.shield[unit], self.alive[unit] = 0.0, 0.0, False
            self._update_solid()

    def _heal(self, medics: np.ndarray) -> None:
        for m in medics:
            t = self.target[m]
            amount = min(MEDIVAC_HEAL_RATE * DT, self.hp_max[t] - self.hp[t], self.energy[m] / MEDIVAC_HEAL_COST)
            if amount > 0:
                self.hp[t] += amount
                self.energy[m] -= amount * MEDIVAC_HEAL_COST

    def _walk(self, walking: np.ndarray, goal: np.ndarray, chase: np.ndarray, edge_to_target: np.ndarray) -> None:
        """Step the ``walking`` units (a mask) towards their goals, sliding along the units they touch."""
        delta = goal - self.pos
        length = np.sqrt(np.einsum("ij,ij->i", delta, delta))
        room = np.where(chase, edge_to_target - self.weapon_range + 1e-3, length)
        stride = self.speed * DT
        step = np.minimum(stride, np.maximum(room, 0.0)) * walking
        move = delta * (step / np.maximum(length, 1e-9))[:, None]
        self.command[walking & (self.command == MOVE) & (length <= stride)] = IDLE
        # slide along the units already touching, instead of pressing into them
        touching = (self.edge < TOUCH) & self.solid_pairs
        if touching.any():
            towards = np.einsum("ij,ijk->ik", touching / np.maximum(self.dist, 1e-9), self.diff)
            towards /= np.maximum(np.sqrt(np.einsum("ij,ij->i", towards, towards)), 1e-9)[:, None]
            into = np.maximum(np.einsum("ij,ij->i", move, towards), 0.0)
            move -= into[:, None] * towards
        units = np.flatnonzero(walking)
        self._place(units, self.pos[units] + move[units])

    def _place(self, units: np.ndarray, new: np.ndarray) -> None:
        """Move ``units`` to ``new``, sliding along walls and map edges instead of entering them."""
        np.minimum(np.maximum(new, self.radius[units, None]), self.upper[units], out=new)
        if self.walls:
            old = self.pos[units]
            ground = self.ground[units]
            r = self.radius[units]
            ok = self._disc_open(new, r) | ~ground
            if not ok.all():
                only_x = np.column_stack([new[:, 0], old[:, 1]])
                only_y = np.column_stack([old[:, 0], new[:, 1]])
                slide_x = self._disc_open(only_x, r)
                new = np.where(ok[:, None], new, np.where(slide_x[:, None], only_x, only_y))
                stuck = ~(self._disc_open(new, r) | ~ground)
                new[stuck] = old[stuck]
        self.pos[units] = new

    def _disc_open(self, centres: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Whether discs at ``centres`` stand clear of walls (a lookup in the clearance field)."""
        x = np.minimum((centres[:, 0] * FIELD_RES).astype(int), self.clearance.shape[1] - 1)
        y = np.minimum((centres[:, 1] * FIELD_RES).astype(int), self.clearance.shape[0] - 1)
        return self.clearance[np.maximum(y, 0), np.maximum(x, 0)] >= radius

    def _separate(self, moved: bool, passes: int = 1) -> None:
        """Push overlapping ground units apart (static ones stay), after measuring the new distances.

        One pass a tick; the distances kept for the next tick's targeting are those
        measured before the push (off by the push, a small fraction of a unit).
        """
        if not moved and not self._overlapping:
            return
        self._measure()
        overlap = -self.edge * self.solid_pairs
        self._overlapping = bool(overlap.max() > 1e-9)
        if not self._overlapping:
            return
        np.maximum(overlap, 0.0, out=overlap)
        dist = self.dist
        unit = self.diff / np.maximum(dist, 1e-9)[..., None]  # from i towards j
        same = dist < 1e-9
        np.fill_diagonal(same, False)
        if same.any():  # units on one spot separate along x, the later one to the right
            order = np.sign(self.rows[None, :] - self.rows[:, None]).astype(float)
            unit[same] = np.stack([order[same], np.zeros(same.sum())], -1)
        push = -np.einsum("ij,ijk->ik", overlap * self.give_way, unit)
        pushed = np.flatnonzero(push.any(axis=1))
        self._place(pushed, self.pos[pushed] + push[pushed])
        if overlap.max() > CROWDED and passes < MAX_PASSES:  # a dense crowd: another pass
            self._separate(True, passes + 1)

    # ------------------------------------------------------------ outcomes
    def team_alive(self, team: int) -> int:
        return int(self.alive[self.team == team].sum())
