"""troupe-study: the paper's whole comparative evaluation (tasks x algorithms x configs x seeds), resumable.

A study file or :class:`Study` names what to train; :meth:`Study.run` trains
every run (a local process pool or Ray), selects the configuration and step
per task and algorithm, re-evaluates the selected models and writes the
report (``troupe_metrics``' tables and figures, the study's own sections, an
HTML page).  Needs the ``study`` extra: ``pip install "troupe-baselines[study]"``.
"""

from troupe_baselines.study.api import Study
from troupe_baselines.study.plan import PlannedRun
from troupe_baselines.study.spec import StudySpec
from troupe_baselines.study.yaml_lines import StudyError

__all__ = ["PlannedRun", "Study", "StudyError", "StudySpec"]
