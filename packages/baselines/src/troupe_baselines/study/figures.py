"""Figure 1 of the study: normalised evaluation-return curves per environment family.

Per task, every selected run's curve is min-max normalised over the selected
runs of all algorithms on the task; per family and algorithm, the curves of
all its tasks and seeds are interpolated onto one grid of the fraction of
the training budget (off- and on-policy runs on one axis, as the paper's
plots) and shown as their mean with one standard deviation shaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

GRID = np.linspace(0.0, 1.0, 41)  # fractions of the budget


def normalised_curves(runs: Any, maximum: dict, metric: str, out: Path) -> list[tuple[str, str]]:
    """Write ``normalised_curves_<family>.png/.pdf``; returns ``(png name, caption)`` of each."""
    from troupe_metrics import figures

    plt = figures._plt()
    written = []
    for family, group in runs.group_by("env").items():
        per_algo: dict[str, list[np.ndarray]] = {}
        for task in group.tasks:
            chosen = [r for r in group.filter(task=task) if maximum[(task, r.algorithm)].config_id == r.config_id]
            values = np.concatenate([r.curve(metric).values for r in chosen])
            lo, hi = float(values.min()), float(values.max())
            for r in chosen:
                curve = r.curve(metric)
                scaled = np.zeros_like(curve.values) if hi == lo else (curve.values - lo) / (hi - lo)
                fraction = curve.steps / curve.steps[-1]
                per_algo.setdefault(r.algorithm, []).append(np.interp(GRID, fraction, scaled))
        fig, ax = plt.subplots(figsize=(6, 4))
        for algo, curves in per_algo.items():
            mean, std = np.mean(curves, axis=0), np.std(curves, axis=0)
            (line,) = ax.plot(GRID, mean, label=f"{algo} ({len(curves)} runs)")
            ax.fill_between(GRID, mean - std, mean + std, color=line.get_color(), alpha=0.2)
        ax.set(xlabel="fraction of the training budget", ylabel=f"normalised {metric}", title=family)
        ax.legend(fontsize=8)
        fig.tight_layout()
        name = f"normalised_curves_{family}"
        figures.save(fig, out / f"{name}.png", out / f"{name}.pdf")
        written.append((f"{name}.png", f"normalised {metric} curves on {family} (Figure 1): mean over tasks and seeds"))
    return written
