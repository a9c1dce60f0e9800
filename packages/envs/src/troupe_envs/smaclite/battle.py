"""The battle simulation over a batch of copies: unit discs that move, collide, shoot, heal and die, 16 ticks/s.

Every state array has the copies on its first axis and the units (allies
first: they are the agents, then the enemies) on its second; the pairwise
ones (distances, offsets, who collides) have each pair of units once on their
last axis (:mod:`~troupe_envs.smaclite.pairs`).  A tick is a few dozen numpy
operations over the whole batch.

Every unit keeps a command: ``IDLE`` (stands, and fires at an opponent that is
already within its weapon range), ``MOVE`` (walks to a point), ``ATTACK``
(walks into range of one target and fires whenever its weapon is ready),
``ATTACK_MOVE`` (the enemy AI: walks to the map's attack point and attacks the
nearest opponent it sees on the way), ``HEAL`` (medivacs) or ``DEAD``.  A tick
of 1/16 s picks targets, fires the weapons that are ready (in a random order,
:mod:`~troupe_envs.smaclite.combat`), heals, moves the units and pushes
overlapping ground units apart; an env step is 8 ticks.
"""

from __future__ import annotations

import numpy as np

from troupe_envs._utils.batched import ALL, Envs
from troupe_envs._utils.einsum import einsum
from troupe_envs.smaclite import combat, movement
from troupe_envs.smaclite.maps import MapSpec
from troupe_envs.smaclite.pairs import PairLayout
from troupe_envs.smaclite.units import (
    MEDIVAC_ENERGY_REGEN,
    SHIELD_REGEN_DELAY,
    SHIELD_REGEN_RATE,
    TICKS_PER_SECOND,
    UNIT_TYPES,
)

IDLE, MOVE, ATTACK, ATTACK_MOVE, HEAL, DEAD = range(6)
TICKS_PER_STEP = 8
DT = 1.0 / TICKS_PER_SECOND
MOVE_AMOUNT = 2.0
SIGHT_RANGE = 9.0
SHOOT_RANGE = 6.0  # SMAC's range for the attack actions (centre to centre)
TIE = np.float32(1e-9)  # a nudge far below any distance: see :meth:`Battle.measure`
DIRECTIONS = np.array([[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]])  # north, south, east, west
# by command: looks for a target when it has none (IDLE, ATTACK_MOVE); walks after a target out of range;
# walks to its point when it has no target; goes IDLE when its target lapses (ATTACK, HEAL)
_SEEKS = np.array([True, False, False, True, False, False])
_CHASES = np.array([False, False, True, True, True, False])
_TO_POINT = np.array([False, True, False, True, False, False])
_ORDERED = np.array([False, False, True, False, True, False])


class Battle:
    """The units of one map in ``num_envs`` copies: ``[copy, unit]`` arrays, allies first."""

    def __init__(self, spec: MapSpec, num_envs: int) -> None:
        self.spec = spec
        self.num_envs = E = num_envs
        types = [UNIT_TYPES[u] for u in (*spec.allies, *spec.enemies)]
        self.types = types
        self.n_agents, self.n_enemies = spec.n_agents, spec.n_enemies
        self.n_units = U = len(types)
        # per unit, the same in every copy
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
        self.mobile = self.speed > 0  # spine crawlers do not move
        self._stride = self.speed * DT  # the farthest a unit walks in a tick
        self.biological = np.array(["biological" in t.attributes for t in types])
        self.line_splash = np.array([t.splash == "line" for t in types])
        self.burst = np.array([t.splash == "burst" for t in types])
        self.any_splash = bool((self.line_splash | self.burst).any())
        bonus_vs = np.array([[bool(a.bonus_vs) and a.bonus_vs in b.attributes for b in types] for a in types])
        self.hit_damage = self.damage[:, None] + self.bonus[:, None] * bonus_vs  # [attacker, target]
        self.opponent = self.team[:, None] != self.team[None, :]
        self.pairs = pairs = PairLayout(self.n_agents, self.n_enemies)
        first, second = pairs.first, pairs.second
        self.pair_radius32 = (self.radius[first] + self.radius[second]).astype(np.float32)
        # zeros to clamp pair arrays against: numpy's maximum of two arrays is vectorised, of an array and a
        # scalar it is not (4x slower on an AVX2 machine)
        self.pair_zeros = np.zeros((E, pairs.n_pairs), np.float32)
        # the sums over pairs of :mod:`movement`, on grids where they are exact: a direction goes to a pair's
        # first unit and, reversed, to its second (:func:`movement.slide`); an overlap pushes each unit of a pair
        # back by half (a unit against a static one: all of it, the static one not at all), the push's matrix
        # taking the overlaps off their grid (its entries divided by the grid's scale, still powers of two)
        self.slide_scale, dtype = pairs.grid(1.01, movement.DIRECTION_RESOLUTION)
        self.slide_matrix = pairs.scatter_matrix(1.0, -1.0, dtype)
        self.push_scale, dtype = pairs.grid(1.01 * float(self.pair_radius32.max(initial=0)), movement.OVERLAP / 2)
        weight = self.mobile.astype(np.float64)
        give_way = weight[:, None] / np.maximum(weight[:, None] + weight[None, :], 1e-9)
        share = give_way / self.push_scale
        self.push_matrix = pairs.scatter_matrix(-share[first, second], share[second, first], dtype)
        same_team = ~self.opponent & ~np.eye(U, dtype=bool)
        # whom a unit may target: opponents, or (medivacs) the biological allies it may heal
        seeks = np.where(self.healer[:, None], same_team & self.biological[None, :], self.opponent)
        # how far (centre to centre) a unit's target may be, by the unit's command: an idle unit keeps and looks
        # for targets within its weapon range (edge to edge), an attack-moving one within sight (medivacs: their
        # reach), an attacking or healing one keeps its target wherever it goes; moving and dead ones have none;
        # -inf where the unit may not target the other at all
        in_range = self.weapon_range[:, None] + self.radius[:, None] + self.radius[None, :]
        reach = np.full((6, U, U), -np.inf, np.float32)
        reach[IDLE] = in_range
        reach[ATTACK_MOVE] = np.where(self.healer[:, None], in_range, SIGHT_RANGE)
        reach[ATTACK] = reach[HEAL] = np.inf
        reach[:, ~seeks] = -np.inf
        self.any_healer = bool(self.healer.any())
        self.any_shield = bool((self.shield_max > 0).any())
        self.healers = np.flatnonzero(self.healer).tolist()
        # whom each unit chooses its targets among, as ``[unit, slot]`` arrays (padded to the larger team): the
        # opponents, medivacs their own team; unit ``_first_candidate[i] + k`` in slot k
        nA, K = self.n_agents, max(self.n_agents, self.n_enemies)
        self._unit_rows = np.arange(U)
        candidate_team = np.where(self.healer, self.team, 1 - self.team)  # opponents; medivacs: their own team
        self._first_candidate = np.where(candidate_team == 1, nA, 0)
        last_candidate = np.where(candidate_team == 1, U, nA)
        slots = self._first_candidate[:, None] + np.arange(K)
        self._candidates = np.minimum(slots, U - 1)
        #: each slot's reach by the unit's command, ``[command, unit, slot]`` (-inf in the padding)
        self._reach_by = np.where(
            slots >= last_candidate[:, None], -np.inf, reach[:, self._unit_rows[:, None], self._candidates]
        )
        # a medivac's candidates (its own team) and their pairs with it
        team = lambda h: np.arange(self._first_candidate[h], last_candidate[h])  # noqa: E731
        self._patients = [(h, team(h), self.pairs.index[h, team(h)]) for h in self.healers]
        #: each slot's reach for the current commands and lives
        self._reach_now = np.full((E, U, K), -np.inf, np.float32)
        self._stale = np.ones(E, bool)  # the copies whose reach must be worked out again
        #: each slot's distance (padding: 1, never in reach)
        self._candidate_dist = np.ones((E, U, K), np.float32)
        self.attack_point = spec.attack_point
        self.pathable = spec.pathable
        self.size = np.array([spec.width, spec.height])
        self.ground = ~self.flying
        self.terrain = movement.Terrain(spec, self.radius, self.flying)
        # offsets into flattened arrays: (copy, pair 0) of [E, P] ones, (copy, axis, pair 0) of [E, 2, P] ones,
        # (copy, axis, unit 0) of [E, 2, U] ones and (unit, unit 0) of [U, U] ones
        P = pairs.n_pairs
        self.pair_rows = (np.arange(E) * P)[:, None]
        self.pair_planes = (np.arange(E * 2) * P).reshape(E, 2, 1)
        self._planes = (np.arange(E * 2) * U).reshape(E, 2, 1)
        self._unit_pairs = np.arange(U) * U
        self._slot_cells = (np.arange(E * U) * K).reshape(E, U)  # (copy, unit, slot 0) in a flat [E, U, K] array
        self._slot_starts = self._slot_cells.reshape(-1)  # (row, slot 0) in a flat [rows, K] array
        self._move_x, self._move_y = MOVE_AMOUNT * DIRECTIONS[:, 0], MOVE_AMOUNT * DIRECTIONS[:, 1]
        # the state of every copy; positions as planes of x and y, ``[copy, axis, unit]``
        self.xy = np.zeros((E, 2, U))
        self.hp = np.zeros((E, U))
        self.shield = np.zeros((E, U))
        self.energy = np.zeros((E, U))
        self.cooldown = np.zeros((E, U))
        self.alive = np.zeros((E, U), bool)
        self.last_hit = np.full((E, U), -np.inf)  # on the clock
        self.command = np.full((E, U), DEAD)
        self.target = np.full((E, U), -1)
        self.point = np.zeros((E, 2, U))  # where a MOVE or ATTACK_MOVE goes
        self.solid_pairs = np.zeros((E, P), bool)  # the pairs of live ground units (the ones that collide)
        self._solid_stale = np.zeros(E, bool)  # the copies with deaths since :attr:`solid_pairs` was worked out
        self.overlapping = np.ones(E, bool)
        #: game time in seconds, shared by the copies (only differences matter: shields' regeneration)
        self.clock = 0.0
        #: each copy's key for the order of its volleys (drawn at reset, :func:`combat.fire_order`)
        self.keys = np.zeros(E, np.uint64)
        self._start = np.concatenate([spec.ally_pos, spec.enemy_pos]).T
        self._start_command = np.where(self.team == 1, ATTACK_MOVE, IDLE)
        self.measure()

    # ------------------------------------------------------------------ reset
    def reset(self, envs: np.ndarray) -> None:
        """The map's start in copies ``envs``."""
        self.xy[envs] = self._start
        self.hp[envs] = self.hp_max
        self.shield[envs] = self.shield_max
        self.energy[envs] = self.start_energy
        self.cooldown[envs] = 0.0
        self.alive[envs] = True
        self.last_hit[envs] = -np.inf
        self.command[envs] = self._start_command
        self.target[envs] = -1
        self.point[envs] = self.attack_point[:, None]
        self.overlapping[envs] = True
        self.update_solid(envs)
        self.measure(envs)
        self._stale[envs] = True

    def kill(self, copies: np.ndarray, units: np.ndarray) -> None:
        """Unit ``units[k]`` of copy ``copies[k]`` dies: no hit points or shields, no command, no target."""
        self.hp[copies, units] = 0.0
        self.shield[copies, units] = 0.0
        self.alive[copies, units] = False
        self.command[copies, units] = DEAD
        self.target[copies, units] = -1
        self._solid_stale[copies] = True
        self._stale[copies] = True

    def update_solid(self, envs: np.ndarray) -> None:
        """The colliding pairs of copies ``envs`` (after deaths)."""
        self._solid_stale[envs] = False
        solid = self.alive[envs] & self.ground
        self.solid_pairs[envs] = solid[:, self.pairs.first] & solid[:, self.pairs.second]

    # ---------------------------------------------------------------- orders
    def order(self, actions: np.ndarray) -> None:
        """Every agent of every copy takes SMAC action ``actions[copy, agent]`` (0, the no-op, changes nothing)."""
        nA = self.n_agents
        self._stale[:] = True  # new commands (and whatever was written into the state since the last step)
        issued = actions != 0
        move, act = (actions >= 2) & (actions < 6), actions >= 6  # 1 (stop): IDLE without a target
        healer = self.healer[:nA]
        command = np.where(act, np.where(healer, HEAL, ATTACK), np.where(move, MOVE, IDLE))
        target = np.where(act, actions - 6 + np.where(healer, 0, nA), -1)
        np.copyto(self.command[:, :nA], command, where=issued)
        np.copyto(self.target[:, :nA], target, where=issued)
        if np.count_nonzero(move):
            way = np.minimum(np.maximum(actions - 2, 0), 3)
            np.copyto(self.point[:, 0, :nA], self.xy[:, 0, :nA] + self._move_x[way], where=move)
            np.copyto(self.point[:, 1, :nA], self.xy[:, 1, :nA] + self._move_y[way], where=move)

    # ------------------------------------------------------------------ ticks
    def run_step(self, step_index: np.ndarray) -> None:
        """The 8 ticks of one env step of every copy; ``step_index`` (each copy's steps so far) keys the volleys."""
        for tick in range(TICKS_PER_STEP):
            self._tick(step_index * TICKS_PER_STEP + tick)

    @property
    def pos(self) -> np.ndarray:
        """The positions as ``[copy, unit, (x, y)]`` (a view of :attr:`xy`)."""
        return self.xy.transpose(0, 2, 1)

    def measure(self, envs: Envs = ALL) -> tuple[np.ndarray, np.ndarray]:
        """Each pair's offset ``diff`` ``[copy, axis, pair]`` (from its first unit to its second) and centre
        distance ``dist`` ``[copy, pair]`` in copies ``envs``' current positions, kept until units move
        (float32: the batch's largest arrays); returns copies ``envs``' two arrays.

        Every offset along x has :data:`TIE` added: units on one spot separate (the later one to the right),
        and no distance is 0."""
        diff = self.pairs.offsets(self.xy[envs].astype(np.float32))
        diff[:, 0] += TIE
        dist = einsum("ekp,ekp->ep", diff, diff)
        np.sqrt(dist, out=dist)
        if envs is ALL:
            self.diff, self.dist = diff, dist
        else:
            self.diff[envs], self.dist[envs] = diff, dist
        return diff, dist

    def _tick(self, counter: np.ndarray) -> None:
        """One tick of every copy: targets, volleys and heals, steps, collisions, cooldowns and regeneration."""
        target = self._choose_targets()
        has = target >= 0
        t = np.maximum(target, 0)
        target_cell = self._unit_pairs + t  # (unit, its target) in a flat [U, U] array
        target_pair = self.pairs.index.take(target_cell)
        edge_t = self.dist.take(self.pair_rows + target_pair) - self.radius - self.radius[t]
        in_range = (edge_t <= self.weapon_range) & has
        ready = (self.cooldown <= 0) & in_range
        if self.any_healer:
            healing = in_range & self.healer
            if np.count_nonzero(healing):
                combat.heal(self, healing)
            ready &= ~self.healer
        if np.count_nonzero(ready):
            combat.fire(self, ready, counter)
        # where each unit walks this tick: after its target until in range, or to its point
        command = self.command  # the fallen are DEAD now
        if np.count_nonzero(self._solid_stale):
            self.update_solid(self._solid_stale.nonzero()[0])
        chase = (has & _CHASES[command]) > in_range
        walking = (chase | (_TO_POINT[command] > has)) & self.mobile
        if np.count_nonzero(walking):
            goal = np.where(chase[:, None], self.xy.take(self._planes + t[:, None]), self.point)
            delta = goal - self.xy
            length = np.sqrt(einsum("eki,eki->ei", delta, delta))
            room = np.where(chase, edge_t - self.weapon_range + 1e-3, length)
            step = np.minimum(np.maximum(room, 0.0), self._stride) * walking
            arrived = (length <= self._stride) & walking & (command == MOVE)
            if np.count_nonzero(arrived):
                command[arrived] = IDLE
                self._stale |= np.logical_or.reduce(arrived, axis=1)
            step = delta * (step / np.maximum(length, 1e-9))[:, None]
            movement.move(self, movement.slide(self, step, target_cell, target_pair, has))
        elif np.count_nonzero(self.overlapping):
            movement.move(self, None)
        np.maximum(self.cooldown - DT, 0.0, out=self.cooldown)
        if self.any_shield:
            regen = (self.clock - self.last_hit >= SHIELD_REGEN_DELAY) & self.alive
            np.minimum(self.shield + SHIELD_REGEN_RATE * DT * regen, self.shield_max, out=self.shield)
        if self.any_healer:
            np.minimum(self.energy + MEDIVAC_ENERGY_REGEN * DT, self.energy_max, out=self.energy)
        self.clock += DT

    def _choose_targets(self) -> np.ndarray:
        """Keep the targets still in reach, drop the others, give idle and attack-moving units the nearest
        opponent in reach (medivacs: the nearest damaged ally); returns :attr:`target`.

        An attacking (healing) unit whose target died (is healed) goes idle and looks for one the next tick.
        Each unit reads its candidates' distances in one row of slots (:attr:`_candidate_dist`).
        """
        command, target = self.command, self.target
        if np.count_nonzero(self._stale):  # commands or lives changed: those copies' reach of each slot
            if self._stale.all():
                self._reach_now = self._reach_in(ALL)
            else:
                envs = self._stale.nonzero()[0]
                self._reach_now[envs] = self._reach_in(envs)
            self._stale[:] = False
        nA, nE = self.n_agents, self.n_enemies
        cand = self._candidate_dist
        block = self.dist[:, : self.pairs.n_opponent_pairs].reshape(-1, nA, nE)  # [copy, ally, enemy]
        cand[:, :nA, :nE] = block
        cand[:, nA:, :nA] = block.transpose(0, 2, 1)
        for h, team, pairs in self._patients:
            cand[:, h, : len(team)] = self.dist[:, pairs]
        valid = cand <= self._reach_now
        for h, team, _ in self._patients:  # medivacs look for and keep damaged allies only
            valid[:, h, : len(team)] &= self.hp[:, team] < self.hp_max[team]
        has = target >= 0
        keep = valid.take(self._slot_cells + np.maximum(target - self._first_candidate, 0)) & has
        search = (_SEEKS[command] > keep).reshape(-1).nonzero()[0]  # the (copy, unit) rows that look for a target
        dropped = has > keep
        if np.count_nonzero(dropped):
            target[dropped] = -1
            idle = dropped & _ORDERED[command]
            command[idle] = IDLE
            self._stale |= np.logical_or.reduce(idle, axis=1)
        if search.size:
            K = cand.shape[2]
            valid = valid.reshape(-1, K).take(search, axis=0)
            # the distances where valid, inf elsewhere: non-negative float32s order as their bits do, and numpy's
            # argmin of int32s is the faster
            dist = np.where(valid, cand.reshape(-1, K).take(search, axis=0), np.float32(np.inf))
            slot = dist.view(np.int32).argmin(axis=1)
            found = valid.reshape(-1).take(self._slot_starts[: len(search)] + slot)  # the nearest is valid when any is
            first = self._first_candidate.take(search % self.n_units)
            target.reshape(-1)[search] = np.where(found, slot + first, -1)
        return target

    def _reach_in(self, envs: Envs) -> np.ndarray:
        """Each slot's reach in copies ``envs`` for their units' current commands and lives."""
        alive = self.alive[envs][:, self._candidates]
        return np.where(alive, self._reach_by[self.command[envs], self._unit_rows], -np.inf)
