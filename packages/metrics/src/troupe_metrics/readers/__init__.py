"""Readers of other tools' logs, behind :func:`load_runs`.

| format | what | algorithm, task, seed from |
|---|---|---|
| ``sacred`` | EPyMARL / pymarl run folders (``metrics.json``, ``config.json``, ``info.json``) | ``config.json``: ``name``, ``env_args.key`` (or ``map_name``), ``seed`` |
| ``sb3`` | Stable-Baselines3 run folders: ``*monitor.csv``, ``progress.csv``/``.json``, ``evaluations.npz``, event files | the arguments, else the folder names (``seed_<n>``) and the monitor's ``env_id`` |
| ``tensorboard`` | ``events.out.tfevents.*`` files (scalars; no TensorFlow needed) | the arguments, else the folder names |
| ``marl-eval`` | marl-eval JSON (``env -> task -> algorithm -> seed -> step``) | the JSON keys |
| ``csv`` | plain CSV, long (``algorithm,task,seed,step,metric,value``) or wide (one column per metric) | the columns |

Canonical curve names: ``return`` (evaluation return), ``win_rate`` and
``train_return`` (returns of training episodes); every native key is kept too.
"""

from troupe_metrics.readers.auto import FORMATS, load_runs
from troupe_metrics.readers.errors import LogFormatError

__all__ = ["FORMATS", "LogFormatError", "load_runs"]
