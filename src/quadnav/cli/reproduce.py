"""``quadnav reproduce``: both approaches over several seeds, figures and a summary table."""

from __future__ import annotations

import argparse

from quadnav.cli.options import (
    add_dataclass_arguments,
    add_limit_options,
    add_rerun_options,
    check_learner_size,
    dataclass_from_args,
    limits_from_args,
    positive_int,
)
from quadnav.cli.world import load_world
from quadnav.experiments.reproduce import reproduce
from quadnav.io import check_output_dir

__all__ = ["DEFAULT_SEEDS", "register"]

DEFAULT_SEEDS = 3
"""Seeds of a default reproduction: six 100-episode runs, a few minutes on 2 cores."""


def register(subparsers: argparse._SubParsersAction) -> None:
    from quadnav.agents import PRESETS, LearnerSettings

    parser = subparsers.add_parser(
        "reproduce", help="reproduce the paper: both approaches over several seeds",
        description="Train the standard and the persistent approach for seeds 0..K-1 on the "
                    "paper map, then write side-by-side figures (loss, success per 5 "
                    "episodes, best paths vs A*) and a summary table (summary.csv, "
                    "summary.md, also printed). Learner settings default to the paper preset.",
    )
    parser.add_argument("--seeds", type=positive_int, default=DEFAULT_SEEDS,
                        help=f"number of seeds K, seeds 0..K-1 (default: {DEFAULT_SEEDS})")
    parser.add_argument("--world", default="fixed",
                        help="world JSON file or 'fixed' for the paper map (default: fixed)")
    parser.add_argument("--output-dir", default="runs/reproduce",
                        help="folder of the runs, figures and tables (default: runs/reproduce)")
    parser.add_argument("--jobs", type=positive_int, default=1,
                        help="runs trained at once in a process pool; results do not "
                             "depend on it (default: 1)")
    parser.add_argument("--engine", choices=["process", "ray"], default="process",
                        help="where the runs train: a local process pool of --jobs workers, "
                             "or Ray tasks (a local cluster of --jobs CPUs, or the one "
                             "RAY_ADDRESS names) for large sweeps (default: process)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")
    parser.add_argument(
        "--preset", choices=PRESETS, default="paper",
        help="learner preset that the setting options below override (default: paper, "
             "the paper's constants; see LearnerSettings.preset)")
    for approach in ("standard", "persistent"):
        parser.add_argument(
            f"--{approach}-preset", choices=PRESETS, default=None,
            help=f"preset of the {approach} runs only (default: --preset); e.g. the "
                 "original experiment is --standard-preset original-code")
    add_rerun_options(parser, "each run already in --output-dir")
    add_dataclass_arguments(parser, LearnerSettings, exclude=("collision",))
    add_limit_options(parser)
    parser.set_defaults(handler=_reproduce)


def _reproduce(args: argparse.Namespace) -> int:
    from quadnav.agents import LearnerSettings
    from quadnav.experiments.reproduce import summary_markdown

    check_output_dir(args.output_dir)
    world = load_world(args.world)
    presets = {a: getattr(args, f"{a}_preset") or args.preset
               for a in ("standard", "persistent")}
    settings = {a: dataclass_from_args(LearnerSettings.preset(name), args)
                for a, name in presets.items()}
    for approach_settings in settings.values():
        check_learner_size(world, approach_settings, limits_from_args(args),
                           runs=min(args.jobs, 2 * args.seeds))
    result = reproduce(args.seeds, settings, args.output_dir, world=world, jobs=args.jobs,
                       progress=not args.no_progress, preset=presets, engine=args.engine,
                       resume=args.resume, overwrite=args.overwrite)
    print(summary_markdown(result.summaries, result.optimal.cost), end="")
    print(f"wrote {result.output_dir}/ (loss.png, success.png, best_paths.png, overview.png, "
          "summary.csv, summary.md, runs.csv and one folder per run)")
    return 0
