"""Sweeps of ``teachbots reproduce`` on Ray: E4's trials sharded over Ray tasks, merged.

Each task runs ``reproduce --shard K/N`` (every N-th E4 trial from K; E1–E3 and E5 are the
same in every shard) in a temporary folder on whatever node Ray gives it, and sends the
folder's files back to the driver, so no shared file system is needed. The driver writes the
shard folders under ``OUT/shards/`` and merges them (``teachbots merge``) into ``OUT``: the
report, summary and figures are byte for byte those of an unsharded run with the same seed.

From Python::

    import teachbots.sweep
    teachbots.sweep.run("runs/e4-sweep", tasks=8, quick=False, trials=10000)

From a shell (a local Ray, or ``--address auto`` inside a cluster)::

    python -m teachbots.sweep --out runs/e4-sweep --tasks 8 --trials 10000

Without Ray (a Slurm array, or any batch system): each job runs one shard, then one job
merges them::

    python -m teachbots.sweep --out runs/shards/3 --shard 3/8 --trials 10000
    python -m teachbots.sweep --out runs/e4-sweep --merge runs/shards/*
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

from . import _core

__all__ = ["run", "shard"]


def shard(k: int, n: int, quick: bool, seed: int, trials: int | None, jobs: int) -> dict:
    """Run shard ``k`` of ``n`` in a temporary folder; return its files ``{path: bytes}``."""
    with tempfile.TemporaryDirectory(prefix=f"teachbots-shard{k}-") as d:
        _core.reproduce(d, quick=quick, seed=seed, trials=trials, shard=(k, n), jobs=jobs)
        files = {}
        for p in sorted(Path(d).rglob("*")):
            if p.is_file():
                files[p.relative_to(d).as_posix()] = p.read_bytes()
        return files


def _write(folder: Path, files: dict) -> None:
    for rel, data in files.items():
        p = folder / rel
        if ".." in Path(rel).parts or Path(rel).is_absolute():
            raise ValueError(f"shard sent a path outside its folder: {rel!r}")
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)


def run(
    out,
    tasks: int = 4,
    quick: bool = False,
    seed: int = 1,
    trials: int | None = None,
    address: str | None = None,
    cpus_per_task: int = 1,
) -> Path:
    """Run ``reproduce`` as ``tasks`` Ray tasks and merge them into ``out``; returns the path
    of the merged report. ``quick``, ``seed`` and ``trials`` as ``reproduce``'s flags (the full
    run unless ``quick``, as on the command line).

    ``address``: a Ray cluster to join (``"auto"`` inside one); None uses the running Ray if
    ``ray.init`` was called, else starts a local one. ``cpus_per_task``: CPUs Ray reserves
    for each task, also its worker threads.
    """
    import ray

    if tasks < 1:
        raise ValueError("tasks must be at least 1")
    if cpus_per_task < 1:
        raise ValueError("cpus_per_task must be at least 1")
    out = Path(out)
    started = False
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
        started = True
    try:
        task = ray.remote(num_cpus=cpus_per_task)(shard)
        refs = [
            task.remote(k, tasks, quick, seed, trials, cpus_per_task) for k in range(tasks)
        ]
        results = ray.get(refs)
    finally:
        if started:
            ray.shutdown()
    shards = out / "shards"
    if shards.exists():
        shutil.rmtree(shards)
    dirs = []
    for k, files in enumerate(results):
        d = shards / f"{k}-of-{tasks}"
        _write(d, files)
        dirs.append(d)
    return Path(_core.merge([str(d) for d in dirs], str(out)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m teachbots.sweep",
        description="teachbots reproduce, E4 sharded over Ray tasks, merged into one report.",
    )
    ap.add_argument("--out", required=True, help="folder of the merged report")
    ap.add_argument("--tasks", type=int, default=4, help="Ray tasks = shards (default 4)")
    ap.add_argument("--quick", action="store_true", help="reproduce --quick")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--trials", type=int, default=None, help="E4 trials (default 1000; 100 quick)")
    ap.add_argument("--address", default=None, help="Ray cluster address ('auto' inside one)")
    ap.add_argument("--cpus-per-task", type=int, default=1)
    ap.add_argument("--shard", metavar="K/N", help="run only shard K of N into --out, without Ray")
    ap.add_argument("--merge", nargs="+", metavar="DIR", help="merge these shard folders into --out")
    a = ap.parse_args(argv)
    if a.shard and a.merge:
        ap.error("--shard and --merge do not go together")
    try:
        if a.merge:
            report = _core.merge(a.merge, a.out)
        elif a.shard:
            try:
                k, n = (int(x) for x in a.shard.split("/"))
            except ValueError:
                ap.error(f"--shard {a.shard!r}: expected K/N, e.g. 3/8")
            report = _core.reproduce(a.out, quick=a.quick, seed=a.seed, trials=a.trials, shard=(k, n))
        else:
            report = run(
                a.out,
                tasks=a.tasks,
                quick=a.quick,
                seed=a.seed,
                trials=a.trials,
                address=a.address,
                cpus_per_task=a.cpus_per_task,
            )
    except (_core.TeachbotsError, ValueError) as e:
        print(f"teachbots: error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {report}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
