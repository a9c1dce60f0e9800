"""SMAC's team reward and the end of a battle: what one env step earns in each copy, and who won.

The reward is SMAC's (``StarCraft2Env.reward_battle``): the damage dealt to
the enemies' hit points and shields, ``reward_death_value`` per enemy killed
and ``reward_win`` for a win; with ``reward_only_positive=False`` minus
``reward_negative_scale`` times the same of the allies, and
``reward_defeat`` for a defeat.  With ``reward_scale`` it is divided by
``max_reward / reward_scale_rate``, so that a complete win is worth
``reward_scale_rate`` (20).  A battle ends when one side has no units left;
a side of medivacs only has lost.
"""

from __future__ import annotations

import numpy as np

from troupe_envs.smaclite.battle import Battle
from troupe_envs.smaclite.config import SMACliteConfig


class TeamReward:
    """Scores a step of every copy by SMAC's rules (the config's reward parameters)."""

    def __init__(self, battle: Battle, config: SMACliteConfig) -> None:
        self.battle = battle
        self.config = config
        enemies = slice(battle.n_agents, None)
        #: the largest return of an episode before scaling: every enemy killed, then the win
        self.max_reward = (
            battle.n_enemies * config.reward_death_value
            + config.reward_win
            + float((battle.hp_max[enemies] + battle.shield_max[enemies]).sum())
        )
        self.fighters = ~battle.healer[: battle.n_agents]

    def __call__(self, health_before: np.ndarray, alive_before: np.ndarray) -> tuple[np.ndarray, ...]:
        """The team reward of each copy's step, whether the allies won it, whether its battle is over (``[copies]``)
        given every unit's hit points plus shields and whether it lived before the step."""
        b, c = self.battle, self.config
        nA = b.n_agents
        alive = b.alive
        lost = health_before - (b.hp + b.shield)
        killed = alive_before & ~alive
        delta_enemy = lost[:, nA:].sum(axis=1) + c.reward_death_value * killed[:, nA:].sum(axis=1)
        allies_left = alive[:, :nA].sum(axis=1)
        enemies_left = alive[:, nA:].sum(axis=1)
        no_fighters = ~(alive[:, :nA] & self.fighters).any(axis=1)  # none left, or medivacs only
        won = (enemies_left == 0) & (allies_left > 0)
        defeated = no_fighters & (enemies_left > 0)
        over = won | defeated | (allies_left == 0)
        if c.reward_only_positive:
            reward = np.abs(delta_enemy)
        else:
            delta_ally = lost[:, :nA].sum(axis=1) + c.reward_death_value * killed[:, :nA].sum(axis=1)
            reward = delta_enemy - c.reward_negative_scale * delta_ally + c.reward_defeat * defeated
        reward = reward + c.reward_win * won
        if c.reward_scale:
            reward = reward / (self.max_reward / c.reward_scale_rate)
        return reward, won, over
