"""Weapons over a batch of copies: the order of a tick's volleys, damage through shields and armour, splash, healing.

Damage follows StarCraft II: a hit does ``damage + bonus`` (bonus against the
target's attribute), shields absorb it first, what reaches hit points is
reduced by armour (a hit that meets no shield by at least 0.5).  Colossi hit
every opponent on a line through the target; banelings burst on contact and
die.  Medivacs heal instead of firing.

The units of a copy that are ready to fire do so one after another, in an
order drawn for that tick from the copy's key (a unit killed earlier in the
tick does not fire; simultaneous kills resolve fairly); across the batch the
k-th shooters of all copies fire together.  The order is a hash of the key,
the tick and the unit (SplitMix64's finaliser), so that a copy's battle
depends on its own key alone, whatever the other copies do.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from troupe_envs.smaclite.units import MEDIVAC_HEAL_COST, MEDIVAC_HEAL_RATE, TICKS_PER_SECOND

if TYPE_CHECKING:
    from troupe_envs.smaclite.battle import Battle

HEAL_PER_TICK = MEDIVAC_HEAL_RATE / TICKS_PER_SECOND
_GOLDEN, _MIX1, _MIX2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_LAST = np.uint64(2**64 - 1)


def fire_order(keys: np.ndarray, counter: np.ndarray, ready: np.ndarray) -> np.ndarray:
    """``[copies, units]``: each copy's ready units first, in the random order of tick ``counter`` of its key."""
    n_units = ready.shape[1]
    z = keys[:, None] + (counter.astype(np.uint64)[:, None] * np.uint64(n_units) + np.arange(n_units, dtype=np.uint64))
    z *= _GOLDEN
    z ^= z >> np.uint64(30)
    z *= _MIX1
    z ^= z >> np.uint64(27)
    z *= _MIX2
    z ^= z >> np.uint64(31)
    z[~ready] = _LAST
    return np.argsort(z, axis=1, kind="stable")


def fire(b: Battle, ready: np.ndarray, counter: np.ndarray) -> None:
    """The ``ready`` units (a ``[copies, units]`` mask) fire at their targets, each copy in its own order."""
    count = ready.sum(axis=1)
    most = int(count.max())
    order = ready.argmax(axis=1)[:, None] if most == 1 else fire_order(b.keys, counter, ready)
    for rank in range(most):
        copies = (count > rank).nonzero()[0]
        _shoot(b, copies, order[copies, rank])


def _shoot(b: Battle, copies: np.ndarray, shooter: np.ndarray) -> None:
    """Unit ``shooter[k]`` of copy ``copies[k]`` fires, unless it or its target died earlier in the tick."""
    target = b.target[copies, shooter]
    ok = (target >= 0) & b.alive[copies, shooter] & b.alive[copies, np.maximum(target, 0)]
    if not ok.all():
        copies, shooter, target = copies[ok], shooter[ok], target[ok]
        if not copies.size:
            return
    b.cooldown[copies, shooter] = b.cooldown_max[shooter]
    if b.any_splash:  # one shooter per copy: the splash volleys can go apart from the others
        splash = b.line_splash[shooter] | b.burst[shooter]
        if splash.any():
            _splash(b, copies[splash], shooter[splash], target[splash])
            if splash.all():
                return
            plain = ~splash
            copies, shooter, target = copies[plain], shooter[plain], target[plain]
    _hit(b, copies, shooter, target)


def _splash(b: Battle, copies: np.ndarray, shooter: np.ndarray, target: np.ndarray) -> None:
    """Colossi's and banelings' volleys: unit ``shooter[k]`` of copy ``copies[k]`` at ``target[k]`` and the
    opponents its beam or burst reaches (a baneling dies of it)."""
    line, burst = b.line_splash[shooter], b.burst[shooter]
    victims = np.zeros((copies.size, b.n_units), bool)
    victims[np.arange(copies.size), target] = True
    if line.any():
        victims[line] |= _on_the_line(b, copies[line], shooter[line], target[line])
    if burst.any():
        c, a = copies[burst], shooter[burst]
        xy = b.xy[c]
        reach = np.hypot(*(xy - xy[np.arange(c.size), :, a][:, :, None]).transpose(1, 0, 2)) - b.radius
        victims[burst] = b.opponent[a] & b.alive[c] & (reach <= b.splash_radius[a][:, None])
    damage(b, copies, shooter, victims)
    if burst.any():
        b.kill(copies[burst], shooter[burst])


def _on_the_line(b: Battle, copies: np.ndarray, shooter: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The live opponents a colossus's beam at ``target`` also hits: on a line across the line of fire."""
    xy = b.xy[copies]
    rows = np.arange(copies.size)
    at = xy[rows, :, target]  # [k, 2]
    axis = at - xy[rows, :, shooter]
    axis /= np.maximum(np.hypot(axis[:, 0], axis[:, 1]), 1e-9)[:, None]
    rel = xy - at[:, :, None]  # [k, 2, units]
    along = rel[:, 0] * axis[:, 0, None] + rel[:, 1] * axis[:, 1, None]
    across = rel[:, 1] * axis[:, 0, None] - rel[:, 0] * axis[:, 1, None]
    near = (np.abs(across) <= b.splash_radius[shooter][:, None] + b.radius) & (np.abs(along) <= b.radius + 0.3)
    return near & b.opponent[shooter] & b.alive[copies]


def damage(b: Battle, copies: np.ndarray, attacker: np.ndarray, victims: np.ndarray) -> None:
    """One volley of unit ``attacker[k]`` of copy ``copies[k]`` on its ``victims[k]`` (a mask over the units)."""
    shield, hp = b.shield[copies], b.hp[copies]
    _take_volleys(b.hit_damage[attacker] * victims, b.attacks[attacker][:, None], b.armor, shield, hp)
    b.shield[copies], b.hp[copies] = shield, hp
    b.last_hit[copies] = np.where(victims, b.clock, b.last_hit[copies])
    dead = victims & (hp <= 0)
    if dead.any():
        k, unit = np.nonzero(dead)
        b.kill(copies[k], unit)


def _hit(b: Battle, copies: np.ndarray, attacker: np.ndarray, target: np.ndarray) -> None:
    """:func:`damage` for volleys without splash: unit ``attacker[k]`` of copy ``copies[k]`` hits ``target[k]``
    alone (the same arithmetic, one number per volley instead of a row over the units)."""
    shield, hp = b.shield[copies, target], b.hp[copies, target]
    _take_volleys(b.hit_damage[attacker, target], b.attacks[attacker], b.armor[target], shield, hp)
    b.shield[copies, target], b.hp[copies, target] = shield, hp
    b.last_hit[copies, target] = b.clock
    dead = hp <= 0
    if dead.any():
        b.kill(copies[dead], target[dead])


def _take_volleys(
    per_hit: np.ndarray, volleys: np.ndarray, armor: np.ndarray, shield: np.ndarray, hp: np.ndarray
) -> None:
    """``shield`` and ``hp`` (changed in place) take ``volleys`` hits of ``per_hit`` each (arrays that broadcast):
    shields absorb first, what reaches hit points loses the armour, by at least 0.5 a hit that met no shield."""
    for n in range(int(volleys.max())):
        hit = per_hit if n == 0 else per_hit * (volleys > n)
        absorbed = np.minimum(shield, hit)
        shield -= absorbed
        rest = hit - absorbed
        hp -= np.maximum(rest - armor, 0.5 * (absorbed == 0)) * (rest > 0)  # (masks by products: faster than where)


def heal(b: Battle, healing: np.ndarray) -> None:
    """The ``healing`` medivacs (a ``[copies, units]`` mask) heal their targets for a tick, paying energy."""
    for m in b.healers:
        copies = healing[:, m].nonzero()[0]
        if not copies.size:
            continue
        target = b.target[copies, m]
        missing = b.hp_max[target] - b.hp[copies, target]
        amount = np.maximum(np.minimum(np.minimum(HEAL_PER_TICK, missing), b.energy[copies, m] / MEDIVAC_HEAL_COST), 0)
        b.hp[copies, target] += amount
        b.energy[copies, m] -= amount * MEDIVAC_HEAL_COST
