"""SMAC's action masks, per-agent observations and global state, with SMAC's feature order and scaling.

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

from troupe_envs.smaclite.battle import SHOOT_RANGE, SIGHT_RANGE, Battle


class ObservationBuilder:
    def __init__(self, battle: Battle, state_last_action: bool = True) -> None:
        self.battle = b = battle
        spec = b.spec
        nA, nE = b.n_agents, b.n_enemies
        self.n_actions = 6 + nE
        self.bits = len(spec.unit_types)
        units = (*spec.allies, *spec.enemies)
        self.type_onehot = np.zeros((b.n_units, self.bits), np.float32)
        for u, name in enumerate(units):
            if self.bits:
                self.type_onehot[u, spec.unit_types.index(name)] = 1.0
        self.ally_shield = int((b.shield_max[:nA] > 0).any())
        self.enemy_shield = int((b.shield_max[nA:] > 0).any())
        self.nf_enemy = 5 + self.enemy_shield + self.bits
        self.nf_ally = 5 + self.ally_shield + self.bits
        self.nf_own = 1 + self.ally_shield + self.bits
        self.obs_dim = 4 + nE * self.nf_enemy + (nA - 1) * self.nf_ally + self.nf_own
        self.nf_ally_state = 4 + self.ally_shield + self.bits
        self.nf_enemy_state = 3 + self.enemy_shield + self.bits
        self.state_last_action = state_last_action
        self.state_dim = nA * self.nf_ally_state + nE * self.nf_enemy_state + (nA * self.n_actions) * state_last_action
        self.others = np.array([[j for j in range(nA) if j != i] for i in range(nA)], int).reshape(nA, nA - 1)
        # the heal targets of a medivac are the allies that are not medivacs
        self.healable = np.array([not t.healer for t in b.types[:nA]])
        self.any_healer = bool(b.healer[:nA].any())
        self.size = np.array([spec.width, spec.height])

    def _health(self, units: slice) -> np.ndarray:
        b = self.battle
        cols = [b.hp[units] / b.hp_max[units]]
        if (b.shield_max[units] > 0).any():
            cols.append(
                np.divide(
                    b.shield[units],
                    b.shield_max[units],
                    out=np.zeros_like(b.shield[units]),
                    where=b.shield_max[units] > 0,
                )
            )
        return np.column_stack(cols)

    def action_masks(self) -> np.ndarray:
        b = self.battle
        nA, nE = b.n_agents, b.n_enemies
        live = b.alive[:nA]
        masks = np.zeros((nA, self.n_actions), np.int8)
        diff = b.pos[None, :, :] - b.pos[:nA, None, :]
        dist = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))  # [agent, unit]
        masks[:, 0] = ~live
        masks[:, 1] = live
        masks[:, 2:6] = b.can_move_all()[:nA] & live[:, None]
        masks[:, 6:] = live[:, None] & b.alive[None, nA:] & (dist[:, nA:] <= SHOOT_RANGE)
        if self.any_healer:
            width = min(nA, nE)
            heal = live[:, None] & (b.alive[:nA] & self.healable)[None, :] & (dist[:, :nA] <= SHOOT_RANGE)
            medics = b.healer[:nA]
            masks[medics, 6:] = 0
            masks[medics, 6 : 6 + width] = heal[medics, :width]
        return masks

    def observe(self, masks: np.ndarray) -> np.ndarray:
        b = self.battle
        nA, nE = b.n_agents, b.n_enemies
        obs = np.zeros((nA, self.obs_dim), np.float32)
        diff = b.pos[None, :, :] - b.pos[:nA, None, :]  # [agent, unit, 2]
        dist = np.sqrt((diff**2).sum(-1))
        health = self._health(slice(None, None))  # [unit, 1 or 2]
        al_health = health[:, : 1 + self.ally_shield]
        en_health = health[:, : 1 + self.enemy_shield]
        live = b.alive[:nA]
        # enemies
        seen = live[:, None] & b.alive[None, nA:] & (dist[:, nA:] < SIGHT_RANGE)
        e = np.zeros((nA, nE, self.nf_enemy), np.float32)
        e[..., 0] = masks[:, 6 : 6 + nE]
        e[..., 1] = dist[:, nA:] / SIGHT_RANGE
        e[..., 2:4] = diff[:, nA:] / SIGHT_RANGE
        e[..., 4 : 5 + self.enemy_shield] = en_health[nA:][None]
        e[..., 5 + self.enemy_shield :] = self.type_onehot[nA:][None]
        e *= seen[..., None]
        # other allies
        o = self.others
        rows = np.arange(nA)[:, None]
        d_al = dist[rows, o]
        visible = live[:, None] & b.alive[o] & (d_al < SIGHT_RANGE)
        a = np.zeros((nA, nA - 1, self.nf_ally), np.float32)
        a[..., 0] = 1.0
        a[..., 1] = d_al / SIGHT_RANGE
        a[..., 2:4] = diff[rows, o] / SIGHT_RANGE
        a[..., 4 : 5 + self.ally_shield] = al_health[o]
        a[..., 5 + self.ally_shield :] = self.type_onehot[o]
        a *= visible[..., None]
        own = np.column_stack([al_health[:nA], self.type_onehot[:nA]])
        obs[:, :4] = masks[:, 2:6]
        k = 4 + nE * self.nf_enemy
        obs[:, 4:k] = e.reshape(nA, -1)
        obs[:, k : k + (nA - 1) * self.nf_ally] = a.reshape(nA, -1)
        obs[:, k + (nA - 1) * self.nf_ally :] = own
        obs[~live] = 0.0
        return obs

    def state(self, last_actions: np.ndarray) -> np.ndarray:
        b = self.battle
        nA = b.n_agents
        health = self._health(slice(None, None))
        rel = (b.pos - self.size / 2) / self.size
        cool = np.where(b.healer, b.energy / np.maximum(b.energy_max, 1e-9), b.cooldown / b.cooldown_max)
        allies = np.column_stack(
            [health[:nA, :1], cool[:nA], rel[:nA], health[:nA, 1 : 1 + self.ally_shield], self.type_onehot[:nA]]
        )
        enemies = np.column_stack(
            [health[nA:, :1], rel[nA:], health[nA:, 1 : 1 + self.enemy_shield], self.type_onehot[nA:]]
        )
        allies *= b.alive[:nA, None]
        enemies *= b.alive[nA:, None]
        parts = [allies.ravel(), enemies.ravel()]
        if self.state_last_action:
            onehot = np.zeros((nA, self.n_actions))
            onehot[np.arange(nA), last_actions] = 1.0
            onehot[last_actions < 0] = 0.0
            parts.append(onehot.ravel())
        return np.concatenate(parts).astype(np.float32)
