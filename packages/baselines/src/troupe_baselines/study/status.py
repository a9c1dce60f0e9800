"""``troupe-study status``: runs done / running / failed / left, environment steps, and the ETA."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from troupe_baselines.study.driver import State, format_duration, is_locked
from troupe_baselines.study.worker import is_finished


def describe(study: Any, study_dir: Path) -> str:
    """The status of the study in ``study_dir`` as a few lines of text."""
    from troupe_baselines.study.api import steps_done
    from troupe_baselines.study.estimate import cpu_seconds, shipped_speeds

    plan = study.plan(study_dir)
    speeds = shipped_speeds()
    state = State(study_dir)
    driving = is_locked(study_dir)
    counts = {"done": 0, "running": 0, "failed": 0, "left": 0}
    steps = total = 0
    seconds = estimated_done = estimated_left = 0.0
    for run in plan:
        record = state.data["runs"].get(run.run_id, {"status": "left"})
        folder = study_dir / run.run_id
        total += run.timesteps
        if is_finished(folder):
            kind = "done"
            steps += run.timesteps
            if record.get("seconds"):
                seconds += record["seconds"]
                estimated_done += cpu_seconds(run, speeds)
        else:
            kind = record["status"] if record["status"] in ("failed", "running") else "left"
            if kind == "running" and not driving:
                kind = "left"  # its driver was stopped
            progress = steps_done(folder)
            steps += progress
            if kind != "failed":
                estimated_left += cpu_seconds(run, speeds) * (1 - progress / run.timesteps)
        counts[kind] += 1
    lines = [
        f"study {study.spec.name!r} in {study_dir}: {len(plan)} runs"
        + (" (the final stage counted with one configuration until the search selects)" if study.spec.search else ""),
        ", ".join(f"{n} {k}" for k, n in counts.items())
        + (" (a driver is running)" if driving else " (no driver running: `troupe-study run` continues it)"),
        f"environment steps {steps:,} of {total:,} ({100 * steps / max(total, 1):.0f} %)",
    ]
    if seconds > 0 and estimated_left > 0:
        slots = state.data.get("slots", 1)
        ratio = seconds / estimated_done
        lines.append(
            f"ETA {format_duration(ratio * estimated_left / slots)} ({slots} runs at once; the runs done took "
            f"{ratio:.2g} x the estimate of presets/data/speeds.yaml, and so will the others)"
        )
    for run_id, record in state.failed().items():
        lines.append(f"failed: {run_id} after {record['attempts']} attempt(s): {record.get('error', '')}")
    return "\n".join(lines)
