"""StarCraft II unit statistics (Legacy of the Void, "faster" game speed, per second), as SMAC fights with.

Values are Liquipedia's, as SMAClite uses them: hit points, shields, armour,
weapon damage (and bonus damage against an attribute), attacks per volley,
weapon cooldown (s), weapon range (edge to edge), movement speed, and the
radius of the unit's disc.  Medivacs heal instead of attacking; banelings
burst on contact; colossi hit a line; spine crawlers do not move.
"""

from __future__ import annotations

from dataclasses import dataclass

TICKS_PER_SECOND = 16  # the game's clock (SMAClite's; StarCraft's "faster" speed has 22.4)
SHIELD_REGEN_RATE = 2.0  # shield points per second ...
SHIELD_REGEN_DELAY = 10.0  # ... after this many seconds without taking damage
MEDIVAC_HEAL_RATE = 12.6  # hit points per second
MEDIVAC_HEAL_COST = 1.0 / 3.0  # energy per hit point healed
MEDIVAC_ENERGY_REGEN = 0.7875  # energy per second


@dataclass(frozen=True)
class UnitType:
    name: str
    hp: float
    shield: float = 0.0
    armor: float = 0.0
    damage: float = 0.0
    bonus: float = 0.0
    bonus_vs: str = ""  # the attribute the bonus damage applies to ("armored", "light")
    attacks: int = 1
    cooldown: float = 1.0
    range: float = 0.1  # melee
    speed: float = 3.15
    radius: float = 0.5
    attributes: tuple[str, ...] = ()
    energy: float = 0.0  # maximum energy (medivac)
    start_energy: float = 0.0
    healer: bool = False
    flying: bool = False
    splash: str = ""  # "line" (colossus) or "burst" (baneling)
    splash_radius: float = 0.0


UNIT_TYPES: dict[str, UnitType] = {
    u.name: u
    for u in (
        UnitType(
            "marine",
            hp=45,
            damage=6,
            cooldown=0.61,
            range=5,
            speed=3.15,
            radius=0.375,
            attributes=("light", "biological"),
        ),
        UnitType(
            "marauder",
            hp=125,
            armor=1,
            damage=10,
            bonus=10,
            bonus_vs="armored",
            cooldown=1.07,
            range=6,
            speed=3.15,
            radius=0.5625,
            attributes=("armored", "biological"),
        ),
        UnitType(
            "medivac",
            hp=150,
            armor=1,
            range=4,
            speed=3.5,
            radius=0.75,
            attributes=("armored", "mechanical"),
            energy=200,
            start_energy=50,
            healer=True,
            flying=True,
        ),
        UnitType(
            "stalker",
            hp=80,
            shield=80,
            armor=1,
            damage=13,
            bonus=5,
            bonus_vs="armored",
            cooldown=1.34,
            range=6,
            speed=4.13,
            radius=0.625,
            attributes=("armored", "mechanical"),
        ),
        UnitType(
            "zealot",
            hp=100,
            shield=50,
            armor=1,
            damage=8,
            attacks=2,
            cooldown=0.86,
            range=0.1,
            speed=3.15,
            radius=0.5,
            attributes=("light", "biological"),
        ),
        UnitType(
            "colossus",
            hp=200,
            shield=150,
            armor=1,
            damage=10,
            bonus=5,
            bonus_vs="light",
            attacks=2,
            cooldown=1.07,
            range=7,
            speed=3.15,
            radius=1.0,
            attributes=("armored", "mechanical", "massive"),
            splash="line",
            splash_radius=1.4,
        ),
        UnitType(
            "zergling",
            hp=35,
            damage=5,
            cooldown=0.497,
            range=0.1,
            speed=4.13,
            radius=0.375,
            attributes=("light", "biological"),
        ),
        UnitType(
            "baneling",
            hp=30,
            damage=16,
            bonus=19,
            bonus_vs="light",
            cooldown=1.0,
            range=0.25,
            speed=3.5,
            radius=0.375,
            attributes=("biological",),
            splash="burst",
            splash_radius=2.2,
        ),
        UnitType(
            "spine_crawler",
            hp=300,
            armor=2,
            damage=25,
            bonus=5,
            bonus_vs="armored",
            cooldown=1.32,
            range=7,
            speed=0.0,
            radius=1.0,
            attributes=("armored", "biological", "structure"),
        ),
    )
}
