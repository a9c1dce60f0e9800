"""``troupe-study run --dry-run``: the runs, environment steps and CPU-hours of a study, before anything starts."""

from __future__ import annotations

from typing import Any

from troupe_baselines.study.estimate import SPEED_TASKS, measure, shipped_speeds, summary
from troupe_baselines.study.spec import family_of


def measured_speeds(study: Any, steps: int) -> dict[tuple[str, str], float]:
    """Speeds timed here: each (algorithm, family) of the plan, its first configuration, ``steps`` steps (per run;
    in a study with seed groups, a group the size of the plan's units of that algorithm on the task timed: the
    steps of all its runs per second)."""
    from troupe_baselines.study.plan import units

    plan_units = units(study.plan(), study.spec.seed_groups)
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

    speeds = shipped_speeds()
    if measure_steps:
        speeds.update(measured_speeds(study, measure_steps))
    plan = study.plan()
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
    return totals
