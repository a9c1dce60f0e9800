"""``troupe-study run --dry-run``: the runs, environment steps and CPU-hours of a study, before anything starts."""

from __future__ import annotations

import os
from typing import Any

from troupe_baselines.study.estimate import SPEED_TASKS, measure, shipped_speeds, summary
from troupe_baselines.study.plan import Unit, replay_bytes, units
from troupe_baselines.study.spec import family_of


def measured_speeds(plan_units: list[Unit], steps: int) -> dict[tuple[str, str], float]:
    """Speeds timed here: each (algorithm, family) of the plan's units, its first configuration, ``steps`` steps
    (per run; with seed groups, a group the size of the units of that algorithm on the task timed: the steps of
    all its runs per second)."""
    size = {(u[0].algorithm, u[0].task): len(u) for u in reversed(plan_units)}  # each pair's first unit
    seen: dict[tuple[str, str], float] = {}
    for unit in plan_units:
        run = unit[0]
        family = family_of(run.task)
        key = (run.algorithm, family)
        if key not in seen:
            task = SPEED_TASKS.get(family, run.task)
            seeds = size.get((run.algorithm, task), len(unit))
            seen[key] = measure(run.algorithm, task, steps, run.hyperparameters, seeds)
            print(f"measured {run.algorithm} on {task}: {seen[key]:,.0f} steps/s", flush=True)
    return seen


def print_dry_run(study: Any, measure_steps: int | None, workers: int | None) -> dict[str, Any]:
    """Print the plan's size and cost per (stage, family, algorithm) and in all; returns the totals."""
    from troupe_baselines.study.backends import default_workers

    plan = study.plan()
    plan_units = units(plan, study.spec.seed_groups)
    speeds = shipped_speeds()
    if measure_steps:
        speeds.update(measured_speeds(plan_units, measure_steps))
    totals = summary(plan, speeds)
    spec = study.spec
    print(
        f"study {spec.name!r}: {len(spec.tasks)} tasks x {len(spec.algorithms)} algorithms x {len(spec.seeds)} seeds, "
        f"{spec.evaluations + 1} evaluations of {spec.eval_episodes} episodes per run"
    )
    print("\n| stage | family | algorithm | runs | env steps | CPU-hours |\n|---|---|---|---|---|---|")
    for (stage, family, label), (runs, steps, hours) in sorted(totals["rows"].items()):
        print(f"| {stage} | {family} | {label} | {runs} | {steps:,} | {hours:,.1f} |")
    cores = workers or default_workers()
    print(
        f"\nin all: {totals['runs']:,} runs, {totals['steps']:,} environment steps, about "
        f"{totals['cpu_hours']:,.0f} CPU-hours (one core per run): {totals['cpu_hours'] / cores:,.1f} hours "
        f"on {cores} cores"
    )
    source = (
        "timed here" if measure_steps else "presets/data/speeds.yaml (the development machine; --measure STEPS: yours)"
    )
    if spec.seed_groups:
        source += (
            f", seed groups of up to {len(spec.seeds)} seeds where the algorithm stacks (smaller where the replay "
            "buffers would not fit)"
            if measure_steps
            else " (of runs alone: with seed groups, --measure STEPS times the groups)"
        )
    print(f"speeds: {source}; re-evaluations not counted")
    print(replay_memory_line(plan_units, cores))
    return totals


def replay_memory_line(plan_units: list[Unit], workers: int) -> str:
    """The most replay memory a unit of the plan may hold (its buffers at capacity), and ``workers`` of them
    beside this machine's memory."""
    largest, where = 0, ""
    for unit in plan_units:
        run = unit[0]
        held = len(unit) * replay_bytes(run)
        if held > largest:
            largest, where = held, f"{run.label} on {run.task}" + (f", {len(unit)} seeds" if len(unit) > 1 else "")
    if not largest:
        return "replay memory: none (no off-policy runs)"
    size = f"{largest / 2**30:,.1f} GiB" if largest >= 2**30 else f"{largest / 2**20:,.0f} MiB"
    line = f"replay memory: up to {size} in one unit ({where}; float32 at capacity)"
    machine = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") if hasattr(os, "sysconf") else 0
    if machine and largest > 0.8 * machine:
        line += f", more than this machine's {machine / 2**30:,.0f} GiB: give that algorithm a smaller buffer_size"
    elif machine and workers * largest > 0.8 * machine:
        line += (
            f"; {workers} such units at once may need {workers * largest / 2**30:,.0f} GiB of this machine's "
            f"{machine / 2**30:,.0f}: run fewer --workers, or give that algorithm a smaller buffer_size"
        )
    return line
