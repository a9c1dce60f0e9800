"""SMAC's action masks, per-agent observations and global state over a batch, with SMAC's feature order and scaling.

Observation of agent ``i`` (zeros once it is dead), SMAC's defaults:

* 4 move flags (north, south, east, west: is the ground a unit ahead open);
* per enemy ``[attackable, dist/9, dx/9, dy/9, hp/max, (shield/max), (type one-hot)]``, zeros
  unless the enemy is alive and within sight (9); ``attackable`` is the mask of the matching
  attack action, as SMAC reads it (for a medivac: the heal action with that index);
* per other ally ``[visible, dist/9, dx/9, dy/9, hp/max, (shield/max), (type)]``;
* own ``[hp/max, (shield/max), (type)]``.

State: per ally ``[hp/max, cooldown/max (medivac: energy/max), x, y, (shield/max), (type)]``,
per enemy ``[hp/max, x, y, (shield/max), (type)]`` with positions relative to the map centre
over its width and height, zeros for the dead; then every agent's last action one-hot.
Shields appear where that side has shielded units; the type one-hot where the map lists
``unit_types``.
"""

from __future__ import annotations

import numpy as np

from troupe_envs._utils.batched import ALL, Envs
from troupe_envs._utils.einsum import einsum
from troupe_envs.smaclite.battle import DIRECTIONS, MOVE_AMOUNT, SHOOT_RANGE, SIGHT_RANGE, Battle


class Observer:
    """What the agents of each copy see: :meth:`look` after the units moved, then masks, observations, state."""

    def __init__(self, battle: Battle, state_last_action: bool = True) -> None:
        self.battle = b = battle
        spec = b.spec
        nA, nE = b.n_agents, b.n_enemies
        self.n_actions = 6 + nE
        bits = len(spec.unit_types)
        self.type_onehot = np.zeros((b.n_units, bits), np.float32)
        if bits:
            kinds = [spec.unit_types.index(u) for u in (*spec.allies, *spec.enemies)]
            self.type_onehot[np.arange(b.n_units), kinds] = 1
        self.ally_shield = int((b.shield_max[:nA] > 0).any())
        self.enemy_shield = int((b.shield_max[nA:] > 0).any())
        self.nf_enemy = 5 + self.enemy_shield + bits
        self.nf_ally = 5 + self.ally_shield + bits
        self.nf_own = 1 + self.ally_shield + bits
        self.obs_dim = 4 + nE * self.nf_enemy + (nA - 1) * self.nf_ally + self.nf_own
        self.nf_ally_state = 4 + self.ally_shield + bits
        self.nf_enemy_state = 3 + self.enemy_shield + bits
        self.state_last_action = state_last_action
        self.state_dim = nA * self.nf_ally_state + nE * self.nf_enemy_state + (nA * self.n_actions) * state_last_action
        self.others = np.array([[j for j in range(nA) if j != i] for i in range(nA)], int).reshape(nA, nA - 1)
        self._rows = np.arange(nA)[:, None]
        # a medivac's action 6 + j heals ally j, when j is no medivac
        self.healable = np.array([not t.healer for t in b.types[:nA]])
        self.medics = np.flatnonzero(b.healer[:nA])
        self.heal_width = min(nA, nE)
        self.shield_scale = np.where(b.shield_max > 0, b.shield_max, 1.0)
        self.cooldown_scale = np.where(b.healer, np.maximum(b.energy_max, 1e-9), b.cooldown_max)
        self._probe_x, self._probe_y = DIRECTIONS[:, 0] * (MOVE_AMOUNT / 2), DIRECTIONS[:, 1] * (MOVE_AMOUNT / 2)
        # the pathable grid with a border of two closed cells (a probe reaches at most one unit past the map), flat
        border = 2
        open_ground = np.pad(spec.pathable, border, constant_values=False)
        self._open, self._open_width = open_ground.reshape(-1), open_ground.shape[1]
        self._open_origin = border * self._open_width + border  # the flat index of map cell (0, 0)
        E = b.num_envs
        self.diff = np.zeros((E, 2, nA, b.n_units))  # from each agent to each unit (x, then y), as last looked
        self.dist = np.zeros((E, nA, b.n_units))
        self.masks = np.zeros((E, nA, self.n_actions), np.int8)

    def look(self, envs: Envs = ALL) -> None:
        """Measure what copies ``envs``' agents see now and update their action masks."""
        b = self.battle
        nA = b.n_agents
        xy = b.xy[envs]
        diff = xy[:, :, None, :] - xy[:, :, :nA, None]  # [copy, axis, agent, unit]
        dist = np.sqrt(einsum("ekij,ekij->eij", diff, diff))
        alive = b.alive[envs]
        live = alive[:, :nA]
        masks = np.zeros((len(xy), nA, self.n_actions), np.int8)
        masks[..., 0] = ~live
        masks[..., 1] = live
        masks[..., 2:6] = self.can_move(xy[:, 0, :nA], xy[:, 1, :nA]) & live[..., None]
        masks[..., 6:] = live[..., None] & alive[:, None, nA:] & (dist[:, :, nA:] <= SHOOT_RANGE)
        if self.medics.size:
            heal = live[..., None] & (alive[:, :nA] & self.healable)[:, None, :] & (dist[:, :, :nA] <= SHOOT_RANGE)
            masks[:, self.medics, 6:] = 0
            masks[:, self.medics, 6 : 6 + self.heal_width] = heal[:, self.medics, : self.heal_width]
        if envs is ALL:
            self.diff, self.dist, self.masks = diff, dist, masks
        else:
            self.diff[envs], self.dist[envs], self.masks[envs] = diff, dist, masks

    def can_move(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether the point half a move away from ``x``, ``y`` is open ground: ``[..., direction]`` (SMAC's move
        feasibility)."""
        x, y = np.floor(x[..., None] + self._probe_x), np.floor(y[..., None] + self._probe_y)
        cell = y * self._open_width + x  # integers, exact in float64
        cell += self._open_origin
        # (units stand on the map, so a probe is inside the border; "clip" only keeps a look-up from failing)
        return self._open.take(cell.astype(np.int64), mode="clip")

    def _health(self, envs: Envs) -> tuple[np.ndarray, np.ndarray]:
        b = self.battle
        return b.hp[envs] / b.hp_max, b.shield[envs] / self.shield_scale

    def observe(self, envs: Envs = ALL) -> np.ndarray:
        """``[copies, agents, obs_dim]`` float32, from the last :meth:`look`."""
        b = self.battle
        nA, nE = b.n_agents, b.n_enemies
        diff, dist, masks = self.diff[envs], self.dist[envs], self.masks[envs]
        alive = b.alive[envs]
        live = alive[:, :nA]
        hp, shield = self._health(envs)
        n = len(alive)
        obs = np.zeros((n, nA, self.obs_dim), np.float32)
        # masks as float32s: numpy multiplies floats by a float 3x faster than by a bool; each feature is written
        # times the mask straight into its strided place (a mask over a whole block of features would run numpy's
        # inner loop over a handful of features at a time)
        seen = (live[..., None] & alive[:, None, :] & (dist < SIGHT_RANGE)).astype(np.float32)
        k = 4 + nE * self.nf_enemy  # the enemies, then the other allies
        enemy = obs[..., 4:k].reshape(n, nA, nE, self.nf_enemy)
        self._write_units(
            enemy, seen[:, :, nA:], masks[..., 6 : 6 + nE], dist[:, :, nA:], diff[:, 0, :, nA:], diff[:, 1, :, nA:],
            hp[:, None, nA:], shield[:, None, nA:] if self.enemy_shield else None, self.type_onehot[nA:],
        )  # fmt: skip
        o, rows = self.others, self._rows
        ally = obs[..., k : k + (nA - 1) * self.nf_ally].reshape(n, nA, nA - 1, self.nf_ally)
        self._write_units(
            ally, seen[:, rows, o], np.float32(1.0), dist[:, rows, o], diff[:, 0, rows, o], diff[:, 1, rows, o],
            hp[:, o], shield[:, o] if self.ally_shield else None, self.type_onehot[o],
        )  # fmt: skip
        # itself
        own = obs[..., self.obs_dim - self.nf_own :]
        own[..., 0] = hp[:, :nA]
        if self.ally_shield:
            own[..., 1] = shield[:, :nA]
        own[..., 1 + self.ally_shield :] = self.type_onehot[:nA]
        obs[..., :4] = masks[..., 2:6]
        obs *= live.astype(np.float32)[..., None]
        return obs

    @staticmethod
    def _write_units(
        block: np.ndarray,
        sees: np.ndarray,
        first: np.ndarray,
        dist: np.ndarray,
        dx: np.ndarray,
        dy: np.ndarray,
        hp: np.ndarray,
        shield: np.ndarray | None,
        onehot: np.ndarray,
    ) -> None:
        """Fill a block of other units' features (``[copies, agents, units, features]``), each times ``sees``:
        ``first`` (attackable; for allies 1), distance and x, y offsets over the sight range, health, shield
        (None: the block has none), unit type."""
        np.multiply(first, sees, out=block[..., 0])
        np.multiply(dist / SIGHT_RANGE, sees, out=block[..., 1])
        np.multiply(dx / SIGHT_RANGE, sees, out=block[..., 2])
        np.multiply(dy / SIGHT_RANGE, sees, out=block[..., 3])
        np.multiply(hp, sees, out=block[..., 4])
        if shield is not None:
            np.multiply(shield, sees, out=block[..., 5])
        np.multiply(onehot, sees[..., None], out=block[..., 5 if shield is None else 6 :])

    def state(self, last_actions: np.ndarray, envs: Envs = ALL) -> np.ndarray:
        """``[copies, state_dim]`` float32; ``last_actions`` ``[copies, agents]`` (-1: none yet)."""
        b = self.battle
        nA, nE = b.n_agents, b.n_enemies
        alive = b.alive[envs]
        n = len(alive)
        hp, shield = self._health(envs)
        rel = (b.pos[envs] - b.size / 2) / b.size  # [copy, unit, 2]
        state = np.zeros((n, self.state_dim), np.float32)
        split = nA * self.nf_ally_state
        allies = state[:, :split].reshape(n, nA, self.nf_ally_state)
        allies[..., 0] = hp[:, :nA]
        cool = np.where(b.healer, b.energy[envs], b.cooldown[envs]) / self.cooldown_scale
        allies[..., 1] = cool[:, :nA]
        allies[..., 2:4] = rel[:, :nA]
        if self.ally_shield:
            allies[..., 4] = shield[:, :nA]
        allies[..., 4 + self.ally_shield :] = self.type_onehot[:nA]
        allies *= alive[:, :nA, None].astype(np.float32)
        end = split + nE * self.nf_enemy_state
        enemies = state[:, split:end].reshape(n, nE, self.nf_enemy_state)
        enemies[..., 0] = hp[:, nA:]
        enemies[..., 1:3] = rel[:, nA:]
        if self.enemy_shield:
            enemies[..., 3] = shield[:, nA:]
        enemies[..., 3 + self.enemy_shield :] = self.type_onehot[nA:]
        enemies *= alive[:, nA:, None].astype(np.float32)
        if self.state_last_action:
            onehot = state[:, end:].reshape(n, nA, self.n_actions)
            copies, agents = np.nonzero(last_actions >= 0)
            onehot[copies, agents, last_actions[copies, agents]] = 1.0
        return state
