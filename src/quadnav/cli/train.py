"""``quadnav train``: train the paper's learner once and write its run folder."""

from __future__ import annotations

import argparse
import math
import sys

from quadnav.cli.options import (
    add_dataclass_arguments,
    add_endpoint_options,
    add_limit_options,
    add_rerun_options,
    apply_endpoints,
    check_learner_size,
    dataclass_from_args,
    limits_from_args,
    nonnegative_int,
)
from quadnav.cli.world import load_world
from quadnav.experiments.runs import RunResult, TrainingDivergedError, execute_run, prepare_run
from quadnav.io import check_output_dir

__all__ = ["register", "summary_lines"]


def register(subparsers: argparse._SubParsersAction) -> None:
    from quadnav.agents import PRESETS, LearnerSettings
    from quadnav.agents.settings import APPROACHES

    train = subparsers.add_parser(
        "train", help="train the Q-learner and write a run folder",
        description="Train the paper's Q-learner (standard or persistent approach) and write "
                    "a run folder: settings.json, episodes.csv, epochs.csv, best_path.json, "
                    "checkpoint.pt and the loss, success and best-path figures. Every "
                    "learner setting below defaults to the paper preset.",
    )
    train.add_argument("--world", default="fixed",
                       help="world JSON file or 'fixed' for the paper map (default: fixed)")
    train.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default: 0)")
    train.add_argument("--output-dir", default="runs",
                       help="parent folder of the run folder (default: runs)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    train.add_argument(
        "--preset", choices=PRESETS, default="paper",
        help="learner preset that the setting options below override (default: paper, "
             "the paper's constants; see LearnerSettings.preset)")
    train.add_argument("--approach", choices=APPROACHES, default=None,
                       help="collision rule: 'standard' ends the episode, 'persistent' stays "
                            "and bans the move (default: the preset's, standard)")
    add_rerun_options(train, "the run of the same name")
    add_dataclass_arguments(train, LearnerSettings, exclude=("collision",))
    add_endpoint_options(train)
    add_limit_options(train)
    train.set_defaults(handler=_train)


def summary_lines(result: RunResult) -> list[str]:
    """Human-readable lines about a finished run."""
    successes = sum(result.reached)
    first = result.first_success
    lines = [
        f"{result.approach}, seed {result.seed}: goal reached in {successes} of "
        f"{len(result.records)} episodes (first: "
        f"{'none' if first is None else f'episode {first}'}), "
        f"{100.0 * result.success_last(20):.0f}% of the last "
        f"{min(20, len(result.records))}; {len(result.epoch_losses)} epochs in "
        f"{result.wall_time_s:.1f} s",
    ]
    if math.isfinite(result.best_cost):
        lines.append(f"best path {result.best_cost:.2f} voxels = {result.cost_ratio:.3f} x "
                     f"the A* optimum ({result.optimal_cost:.2f})")
    else:
        lines.append("no episode reached the goal: no best_path.json")
    lines.append(f"wrote {result.folder}/")
    return lines


def _train(args: argparse.Namespace) -> int:
    from quadnav.agents import LearnerSettings

    check_output_dir(args.output_dir)
    world = apply_endpoints(load_world(args.world), args)
    settings = dataclass_from_args(LearnerSettings.preset(args.preset), args)
    if args.approach is not None:
        settings = settings.replace(approach=args.approach)
    check_learner_size(world, settings, limits_from_args(args))
    run = prepare_run(world, settings, args.seed, args.output_dir, preset=args.preset)
    try:
        result = execute_run(run, progress=not args.no_progress, resume=args.resume,
                             overwrite=args.overwrite)
    except KeyboardInterrupt:
        print(f"quadnav train: the episodes run so far are in {run.folder}.partial/; "
              "rerun with --resume to continue", file=sys.stderr)
        raise
    except TrainingDivergedError as error:
        print(f"quadnav train: {error}", file=sys.stderr)
        return 1
    for line in summary_lines(result):
        print(line)
    return 0
