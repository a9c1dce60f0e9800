"""Figures with matplotlib (the ``plot`` extra): curves, normalised returns, rankings, aggregates.

Every function returns the matplotlib ``Figure`` and, given ``path``, saves
it (PNG or PDF by the suffix).  matplotlib is imported on first use.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from troupe_metrics.align import align
from troupe_metrics.paper import Estimate
from troupe_metrics.runs import RunSet


def _plt():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as err:  # pragma: no cover - depends on the installation
        raise ImportError('figures need matplotlib: pip install "troupe-metrics[plot]"') from err
    return plt


def _save(fig, path: str | Path | None):
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, bbox_inches="tight", dpi=150)
    return fig


def save(fig, *paths: str | Path) -> None:
    """Save ``fig`` to every path (PNG or PDF by the suffix) and close it."""
    for path in paths:
        _save(fig, path)
    _plt().close(fig)


def training_curves(runs: RunSet, task: str, metric: str = "return", path: str | Path | None = None, band: str = "std"):
    """Mean over seeds per algorithm with a shaded band (``"std"`` or ``"minmax"``), as the paper's figure 8."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for algorithm, group in runs.filter(task=task).group_by("algorithm").items():
        grid, values = align([r.curve(metric) for r in group])
        logged = ~np.isnan(values).all(axis=0)  # grid points some seed logged near (all, for evaluation steps)
        grid, values = grid[logged], values[:, logged]
        mean = np.nanmean(values, axis=0)
        lo, hi = (
            (mean - np.nanstd(values, axis=0), mean + np.nanstd(values, axis=0))
            if band == "std"
            else (np.nanmin(values, axis=0), np.nanmax(values, axis=0))
        )
        (line,) = ax.plot(grid, mean, label=algorithm)
        ax.fill_between(grid, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set(title=task, xlabel="environment steps", ylabel=metric)
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    return _save(fig, path)


def normalised_returns_bars(estimates: Mapping[tuple[str, str], Estimate], path: str | Path | None = None):
    """Normalised average returns per environment and algorithm (the paper's figure 1)."""
    plt = _plt()
    envs = list(dict.fromkeys(e for e, _ in estimates))
    algos = list(dict.fromkeys(a for _, a in estimates))
    # the bars take 1.5 + 1.2 inches per four bars, the legend (right of the axes, covering nothing) 1.5 inches
    fig, ax = plt.subplots(figsize=(3 + 1.2 * len(envs) * max(1, len(algos)) / 4, 4))
    width = 0.8 / max(len(algos), 1)
    for j, algo in enumerate(algos):
        xs = [i + j * width for i, env in enumerate(envs) if (env, algo) in estimates]
        means = [estimates[(env, algo)].mean for env in envs if (env, algo) in estimates]
        stds = [estimates[(env, algo)].std for env in envs if (env, algo) in estimates]
        ax.bar(xs, means, width, yerr=stds, label=algo, capsize=2)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(envs))], [e.upper() for e in envs])
    ax.set(xlabel="environment", ylabel="normalised average return", ylim=(0, 1.05))
    ax.legend(frameon=False, fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()
    return _save(fig, path)


def ranking_bars(
    mean_ranks: Mapping[str, Mapping[str, float]],
    intervals: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
    path: str | Path | None = None,
):
    """Mean ranks per metric (one panel each; 1 = best), with bootstrap intervals, as the paper's figure 2."""
    plt = _plt()
    metrics = list(mean_ranks)
    fig, axes = plt.subplots(1, len(metrics), figsize=(3 * len(metrics), 3.2), squeeze=False)
    for ax, metric in zip(axes[0], metrics):
        algos = list(mean_ranks[metric])
        values = [mean_ranks[metric][a] for a in algos]
        err = None
        if intervals and metric in intervals:
            lo = [values[i] - intervals[metric][a][0] for i, a in enumerate(algos)]
            hi = [intervals[metric][a][1] - values[i] for i, a in enumerate(algos)]
            err = [lo, hi]
        ax.bar(range(len(algos)), values, yerr=err, capsize=3, color="tab:blue")
        ax.set_xticks(range(len(algos)), algos, rotation=45, ha="right")
        ax.set(title=metric, ylabel="mean rank (lower is better)")
    fig.tight_layout()
    return _save(fig, path)


def interval_plot(
    points: Mapping[str, np.ndarray],
    intervals: Mapping[str, np.ndarray],
    metric_names: Sequence[str],
    path=None,
    xlabel: str = "normalised score",
):
    """Point estimates and intervals per algorithm for each aggregate (rliable's ``plot_interval_estimates``).

    ``xlabel`` names the scores the aggregates were computed on; every panel's x axis shows it.
    """
    plt = _plt()
    algos = list(points)
    fig, axes = plt.subplots(
        1, len(metric_names), figsize=(3 * len(metric_names), 1.0 + 0.45 * len(algos)), squeeze=False
    )
    for m, (ax, name) in enumerate(zip(axes[0], metric_names)):
        for i, algo in enumerate(algos):
            lo, hi = intervals[algo][0][m], intervals[algo][1][m]
            ax.barh(i, hi - lo, left=lo, height=0.6, alpha=0.6)
            ax.vlines(points[algo][m], i - 0.3, i + 0.3, color="k")
        ax.set_yticks(range(len(algos)), algos if m == 0 else [""] * len(algos))
        ax.set(title=name, xlabel=xlabel)
    fig.tight_layout()
    return _save(fig, path)


def performance_profile_plot(
    taus, profiles: Mapping[str, np.ndarray], bands: Mapping[str, np.ndarray] | None = None, path=None
):
    """Fraction of runs above each normalised score threshold, with bootstrap bands."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for algo, profile in profiles.items():
        (line,) = ax.plot(taus, np.ravel(profile), label=algo)
        if bands is not None and algo in bands:
            ax.fill_between(taus, bands[algo][0], bands[algo][1], color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set(xlabel=r"normalised score $\tau$", ylabel=r"fraction of runs with score > $\tau$", ylim=(0, 1.02))
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    return _save(fig, path)
