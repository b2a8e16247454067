"""teachbots.sweep on a local Ray head (loopback): a 4-task E4 sweep merges to the report of
an unsharded run of the same build, byte for byte."""

from pathlib import Path

import pytest
import ray

import teachbots
import teachbots.sweep


@pytest.fixture(scope="module")
def local_ray():
    # A Ray head of our own on the loopback, two CPUs (this machine's), no dashboard; ended by
    # ray.shutdown(), which stops exactly the processes this init started.
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        log_to_driver=False,
    )
    yield
    ray.shutdown()


def files(folder: Path) -> dict:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def runs(local_ray, tmp_path_factory):
    """An unsharded quick run (40 E4 trials) and the same as a 4-task sweep on Ray."""
    base = tmp_path_factory.mktemp("sweep")
    whole, merged = base / "whole", base / "merged"
    teachbots.reproduce(whole, quick=True, seed=2, trials=40)
    report = teachbots.sweep.run(merged, tasks=4, quick=True, seed=2, trials=40)
    assert report == merged / "report.md"
    return whole, merged


def test_a_four_task_sweep_merges_to_the_unsharded_report(runs):
    whole, merged = runs
    a = files(whole)
    b = {k: v for k, v in files(merged).items() if not k.startswith("shards/")}
    # An unsharded run is one shard of one: its shard.json and wall-clock timing.json are its
    # own; every file of the report is byte for byte the merged one.
    a.pop("shard.json")
    a.pop("timing.json")
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name] == b[name], f"{name} differs between the sweep and the unsharded run"
    assert {"report.md", "summary.json", "data/e4_trials.csv"} <= set(a)
    shards = sorted(p.name for p in (merged / "shards").iterdir())
    assert shards == ["0-of-4", "1-of-4", "2-of-4", "3-of-4"]


def test_merge_refuses_an_incomplete_set(runs, tmp_path):
    _, merged = runs
    dirs = sorted((merged / "shards").iterdir())[:3]
    with pytest.raises(teachbots.LabError, match="shard 3/4"):
        teachbots.merge(dirs, tmp_path / "m")
    with pytest.raises(ValueError, match="0 <= K < N"):
        teachbots.reproduce(tmp_path / "x", quick=True, shard=(3, 3))


def test_without_ray_shards_and_merge_from_the_command_line(runs, tmp_path):
    """The Slurm-array path of the README: one process per shard, then one merge."""
    import subprocess
    import sys

    whole, _ = runs
    common = ["--quick", "--seed", "2", "--trials", "40"]
    dirs = []
    for k in range(2):
        d = tmp_path / f"s{k}"
        p = subprocess.run(
            [sys.executable, "-m", "teachbots.sweep", "--out", str(d), "--shard", f"{k}/2", *common],
            capture_output=True,
            text=True,
        )
        assert p.returncode == 0, p.stderr
        dirs.append(str(d))
    out = tmp_path / "merged"
    p = subprocess.run(
        [sys.executable, "-m", "teachbots.sweep", "--out", str(out), "--merge", *dirs],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert (out / "report.md").read_bytes() == (whole / "report.md").read_bytes()
    assert (out / "summary.json").read_bytes() == (whole / "summary.json").read_bytes()
    p = subprocess.run(
        [sys.executable, "-m", "teachbots.sweep", "--out", str(out), "--shard", "2/2"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 1 and "0 <= K < N" in p.stderr
