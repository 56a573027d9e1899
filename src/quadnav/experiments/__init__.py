"""Experiments with the paper's learner: run folders, figures and the reproduction.

- :mod:`quadnav.experiments.runs`: one training run written to a run folder
  (``quadnav train``).
- :mod:`quadnav.experiments.reproduce`: both approaches over several seeds, with
  side-by-side figures and a summary table (``quadnav reproduce``).
- :mod:`quadnav.experiments.figures`, :mod:`~quadnav.experiments.metrics` and
  :mod:`~quadnav.experiments.records`: the figures, scores and files they share.
"""

from quadnav.experiments.metrics import (
    first_success,
    mean_std,
    success_per_block,
    success_rate_last,
)
from quadnav.experiments.records import EPISODE_COLUMNS, read_episodes_csv
from quadnav.experiments.runs import RunResult, run_name, train_run

__all__ = [
    "EPISODE_COLUMNS",
    "RunResult",
    "first_success",
    "mean_std",
    "read_episodes_csv",
    "run_name",
    "success_per_block",
    "success_rate_last",
    "train_run",
]
