"""``quadnav generalist train``: train the generalist agent into a resumable run folder."""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import TYPE_CHECKING

from quadnav.cli.options import (
    add_dataclass_arguments,
    add_limit_options,
    dataclass_from_args,
    limits_from_args,
)
from quadnav.io import check_output_dir

if TYPE_CHECKING:
    from quadnav.agents.generalist import GeneralistSettings
    from quadnav.limits import Limits

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    from quadnav.agents.generalist import GeneralistSettings

    generalist = subparsers.add_parser(
        "generalist", help="train the generalist agent (one policy for unseen worlds)")
    sub = generalist.add_subparsers(dest="generalist_command", metavar="ACTION")
    sub.required = True
    train = sub.add_parser(
        "train", help="train a generalist into a run folder (resumable)",
        description="Train the generalist: Q targets from the full-map optimum of many worlds, "
                    "on the states the network itself visits (DAgger). Writes settings.json, "
                    "pool.npz, checkpoint.pt (after every segment), progress.csv, TensorBoard "
                    "scalars under tb/ and generalist.pt. Rerunning the same command into the "
                    "same folder continues from the last checkpoint, to the same weights.")
    train.add_argument("--output-dir", required=True, help="run folder")
    train.add_argument("--families", nargs="+", default=None, metavar="FAMILY",
                       help="world families of quadnav.worldgen (default: all)")
    train.add_argument("--sizes", nargs="+", default=None, metavar="SIZE",
                       help="world sizes: paper, medium, large or WxDxH in m "
                            "(default: paper medium large 8x6x3 12x10x6)")
    train.add_argument("--engine", choices=["process", "ray"], default="process",
                       help="run here, or as one Ray task (same weights) (default: process)")
    train.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_dataclass_arguments(train, GeneralistSettings)
    add_limit_options(train)
    train.set_defaults(handler=_train)


def _check_size(settings: GeneralistSettings, limits: Limits) -> None:
    """Refuse, before generating a world, a pool, envs, rollouts or a network past the
    limits (:mod:`quadnav.limits`)."""
    from quadnav.envs.belief import OBS_SIZE
    from quadnav.grid import PAPER_RESOLUTION_M
    from quadnav.limits import check_grid, check_memory
    from quadnav.worldgen import resolve_size

    voxels = [check_grid(size.lower, size.upper, PAPER_RESOLUTION_M, limits,
                         what=f"world size {size.name!r}", smaller="smaller --sizes")
              for size in (resolve_size(name) for name in settings.sizes)]
    h = float(settings.hidden)
    parts = {
        # occupancy (uint8) and cost-to-go (float64) of every world; the pool cycles
        # over the sizes
        f"a pool of {settings.pool_size:,} worlds":
            settings.pool_size * sum(voxels) / len(voxels) * 9.0,
        # each robot's belief map, one byte per voxel of the largest world
        f"{settings.num_envs:,} envs": settings.num_envs * max(voxels) * 1.0,
        f"rollouts of {settings.num_envs:,} x {settings.rollout_steps:,} steps":
            4.0 * settings.num_envs * settings.rollout_steps * OBS_SIZE,
        # weights, gradients and Adam's two moments (float32)
        f"a network of {settings.hidden:,} hidden units": 16.0 * (OBS_SIZE * h + h * h + 27 * h),
    }
    for what, nbytes in parts.items():
        check_memory(nbytes, limits, what)
    check_memory(sum(parts.values()), limits, "the generalist's pool, envs, rollouts and network")


def _train(args: argparse.Namespace) -> int:
    from quadnav.agents.generalist import GeneralistSettings, train_generalist

    check_output_dir(args.output_dir)
    settings = dataclass_from_args(GeneralistSettings(), args)
    if args.families:
        settings = dataclasses.replace(settings, families=tuple(args.families))
    if args.sizes:
        settings = dataclasses.replace(settings, sizes=tuple(args.sizes))
    _check_size(settings, limits_from_args(args))
    begin = time.perf_counter()
    if args.engine == "ray":
        import ray

        ray.init(num_cpus=settings.threads, ignore_reinit_error=True, log_to_driver=True)
        task = ray.remote(num_cpus=settings.threads)(train_generalist)
        weights = ray.get(task.remote(settings, args.output_dir))
    else:
        weights = train_generalist(settings, args.output_dir, progress=not args.no_progress)
    elapsed = time.perf_counter() - begin
    if weights.exists():
        print(f"trained in {elapsed:.0f} s; wrote {weights}")
        return 0
    print(f"stopped after {elapsed:.0f} s at a checkpoint in {args.output_dir}; rerun to continue")
    return 1
