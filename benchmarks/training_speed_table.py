"""The table and summary line of ``benchmarks/training_speed.py``, from its runs' records.

A record is one run of one side: ``side`` ("ours" or "epymarl"), ``task``, ``algorithm``,
``round``, ``started`` (epoch seconds), ``load_before`` (the 1-minute load average before it)
and either ``error`` or ``t_env``, ``seconds``, ``steps_per_second``, ``updates`` (ours also
the replay buffer's and target cache's memory).
"""

from __future__ import annotations

import os
import statistics
import time

Results = dict[tuple[str, str], list[dict]]  # (task, algorithm) -> its runs, both sides, in run order

HEADER = (
    "| task | algorithm (EPyMARL's networks) | ours steps/s | EPyMARL steps/s | ours/EPyMARL (rounds) "
    "| updates ours / EPyMARL | replay memory per episode (vs float32) | target cache per episode (hit rate) |"
)


def _ok(runs: list[dict]) -> list[dict]:
    return [r for r in runs if "error" not in r]


def _median_sps(runs: list[dict]) -> float | None:
    good = [r["steps_per_second"] for r in _ok(runs)]
    return statistics.median(good) if good else None


def _ratio(ours: list[dict], theirs: list[dict]) -> str:
    o, e = _median_sps(ours), _median_sps(theirs)
    if not (o and e):
        return "-"
    per_round = [
        a["steps_per_second"] / b["steps_per_second"]
        for a, b in zip(ours, theirs)
        if "error" not in a and "error" not in b
    ]
    spread = f" ({min(per_round):.1f}-{max(per_round):.1f})" if len(per_round) > 1 else ""
    return f"{o / e:.1f}x{spread}"


def _memory(ours: list[dict]) -> list[str]:
    last = next(iter(reversed(_ok(ours))), {})
    if "buffer_bytes_per_episode" not in last:
        return ["- (on-policy)", "-"]
    cells = [f"{last['buffer_bytes_per_episode']:,.0f} B ({last['buffer_vs_float32']:.0%})"]
    if "cache_bytes_per_episode" in last:
        cells.append(f"{last['cache_bytes_per_episode']:,.0f} B ({last['cache_hit_rate']:.0%})")
    else:
        cells.append("- (off)")
    return cells


def row(task: str, label: str, runs: list[dict], with_epymarl: bool) -> str:
    """One table row: each side's median steps/s over its rounds, the ratio of the medians."""
    ours = [r for r in runs if r["side"] == "ours"]
    theirs = [r for r in runs if r["side"] == "epymarl"]
    o, e = _median_sps(ours), _median_sps(theirs)
    cells = [task, label, f"{o:,.0f}" if o else "failed (see --log)"]
    if with_epymarl:
        cells.append(f"{e:,.0f}" if e else "failed (see --log)")
        cells.append(_ratio(ours, theirs))
        first = [str(r["updates"]) for r in (_ok(ours)[:1] + _ok(theirs)[:1])]
        cells.append(" / ".join(first) if len(first) == 2 else "-")
    else:
        cells += ["- (not installed)", "-", "-"]
    return "| " + " | ".join(cells + _memory(ours)) + " |"


def table(results: Results, labels: dict[tuple[str, str], str], with_epymarl: bool) -> str:
    """The markdown table, one row per (task, algorithm) in ``results``' order."""
    lines = [HEADER, "|" + "---|" * (HEADER.count(" | ") + 1)]
    lines += [row(task, labels[task, alg], runs, with_epymarl) for (task, alg), runs in results.items()]
    return "\n".join(lines)


def summary(results: Results, extra: str) -> str:
    """When, how many steps per task, how many rounds, and the load average seen before the runs."""
    runs = [r for v in results.values() for r in v]
    loads = [r["load_before"] for r in runs]
    steps: dict[str, int] = {}
    for r in _ok(runs):
        steps[r["task"]] = min(steps.get(r["task"], r["t_env"]), r["t_env"])
    stamp = sorted(time.strftime("%Y-%m-%d %H:%M", time.localtime(r["started"])) for r in runs)
    rounds = max(len([r for r in v if r["side"] == "ours"]) for v in results.values())
    per_task = ", ".join(f"{task} {n:,}" for task, n in steps.items())
    return (
        f"{stamp[0]} to {stamp[-1]}, {os.cpu_count()} cores, at least {per_task} env steps per run from scratch, "
        f"median of {rounds} alternating round(s), {extra}, load average {min(loads):.1f}-{max(loads):.1f} "
        "before the runs"
    )
