"""troupe-metrics: the paper's evaluation metrics and reliability metrics, on anyone's logs.

>>> from troupe_metrics import load_runs, max_returns
>>> runs = load_runs("results/sacred")          # EPyMARL, SB3, TensorBoard, marl-eval, CSV
>>> table = max_returns(runs)                   # {(task, algorithm): Estimate(mean, std, ...)}
"""

from troupe_metrics.paper import average_returns, max_returns, normalised_returns, win_rates
from troupe_metrics.readers import FORMATS, DroppedInputWarning, DuplicateRunWarning, LogFormatError, load_runs
from troupe_metrics.runs import Curve, EpisodeReturns, Run, RunSet

__version__ = "0.1.0"

__all__ = [
    "FORMATS",
    "Curve",
    "DroppedInputWarning",
    "DuplicateRunWarning",
    "EpisodeReturns",
    "LogFormatError",
    "Run",
    "RunSet",
    "__version__",
    "average_returns",
    "load_runs",
    "max_returns",
    "normalised_returns",
    "win_rates",
]
