"""Readers of other tools' logs, behind :func:`load_runs`.

* ``sacred``: EPyMARL / pymarl run folders (``metrics.json``, ``config.json``,
  ``info.json``); algorithm, task and seed from ``config.json`` (``name``,
  ``env_args.key`` or ``map_name``, ``seed``).
* ``sb3``: Stable-Baselines3 run folders (``*monitor.csv``, ``progress.csv`` /
  ``.json``, ``evaluations.npz``, event files); algorithm, task and seed from
  the arguments, else SB3's TensorBoard folder name (``PPO_1``), the Monitor's
  ``env_id`` and ``seed_<n>`` in the path; what is guessed from folder names
  is listed in ``Run.guessed``.
  troupe-baselines run folders are SB3-style too, and their ``run.json`` names
  the algorithm, task, seed and hyperparameters.
* ``tensorboard``: ``events.out.tfevents.*`` scalars (no TensorFlow needed).
* ``marl-eval``: marl-eval JSON (``env -> task -> algorithm -> seed -> step``).
* ``csv``: plain CSV, long (``algorithm,task,seed,step,metric,value``) or wide
  (one column per metric).

Canonical curve names: ``return`` (evaluation return), ``win_rate`` and
``train_return`` (returns of training episodes); every native key is kept too.
"""

from troupe_metrics.readers.auto import FORMATS, load_runs
from troupe_metrics.readers.errors import DroppedInputWarning, DuplicateRunWarning, LogFormatError

__all__ = ["FORMATS", "DroppedInputWarning", "DuplicateRunWarning", "LogFormatError", "load_runs"]
