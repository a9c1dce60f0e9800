"""SMAC's team reward and the end of a battle: what one env step of orders earns, and who won.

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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from troupe_envs.smaclite.battle import Battle
from troupe_envs.smaclite.config import SMACliteConfig


@dataclass(frozen=True)
class Outcome:
    """What one env step did: the team reward, whether the allies won, whether the battle is over."""

    reward: float
    won: bool
    over: bool


class TeamReward:
    """Plays a battle step by step and scores each step by SMAC's rules (the config's reward parameters)."""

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

    def play(self, orders: Sequence[int], rng: np.random.Generator) -> Outcome:
        """Give agent ``i`` the SMAC action ``orders[i]`` (already checked), run the step's ticks and score them."""
        b, c = self.battle, self.config
        nA = b.n_agents
        before_hp = b.hp + b.shield
        before_alive = b.alive.copy()
        for i, action in enumerate(orders):
            b.order(i, action)
        b.run_step(rng)

        lost = before_hp - (b.hp + b.shield)
        killed = before_alive & ~b.alive
        delta_enemy = lost[nA:].sum() + c.reward_death_value * killed[nA:].sum()
        allies_left, enemies_left = b.team_alive(0), b.team_alive(1)
        only_medivacs = allies_left > 0 and bool(b.healer[:nA][b.alive[:nA]].all())
        won = enemies_left == 0 and allies_left > 0
        lost_battle = (allies_left == 0 or only_medivacs) and enemies_left > 0
        over = won or lost_battle or (allies_left == 0 and enemies_left == 0)
        if c.reward_only_positive:
            reward = abs(delta_enemy)
        else:
            delta_ally = lost[:nA].sum() + c.reward_death_value * killed[:nA].sum()
            reward = delta_enemy - c.reward_negative_scale * delta_ally
        if won:
            reward += c.reward_win
        elif lost_battle and not c.reward_only_positive:
            reward += c.reward_defeat
        if c.reward_scale:
            reward = reward / (self.max_reward / c.reward_scale_rate)
        return Outcome(float(reward), bool(won), bool(over))
