"""teachbots.World and teachbots.VecWorld: shapes, determinism, the controls, tables, errors."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import teachbots
from teachbots import VecWorld, World


def test_multi_target_shapes_and_kinds():
    w = World("multi-target", seed=3)
    assert w.n_robots == 8
    assert list(w.kinds()) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert w.poses().shape == (8, 3) and w.poses().dtype == np.float64
    w.step(5)
    assert w.time_ms == 5 * w.step_ms and w.steps == 5
    s = w.sensors()
    assert s["distance"].shape == (8, 4) and s["distance"].dtype == np.uint8
    assert s["ir"].shape == (8, 16, 3) and s["ir"].dtype == np.uint32
    assert s["payload"].shape == (8, 16, 2)
    # Chasers hear the targets' carriers (IDs 4..7) somewhere in a 2 x 2 m arena; nobody
    # hears itself.
    ids = w.ids()
    for i, rid in enumerate(ids):
        assert not s["ir"][i, rid].any()
    o = w.outputs()
    assert o["motor"].shape == (8, 2) and o["motor"].dtype == np.int8
    assert set(np.unique(o["behaviour"])) <= {0, 1}
    assert o["behaviour"][4:].tolist() == [0, 0, 0, 0]  # targets only avoid
    assert w.wheels().shape == (8, 2)


def test_same_seed_same_trajectory_other_seed_other():
    a, b, c = World("multi-target", seed=7), World("multi-target", seed=7), World("multi-target", seed=8)
    for w in (a, b, c):
        w.step(300)
    assert a.pose_hash() == b.pose_hash()
    assert np.array_equal(a.poses(), b.poses())
    assert a.pose_hash() != c.pose_hash()


def test_vec_world_runs_of_worlds_step_as_the_single_worlds():
    # 20 worlds on 2 threads: a block of 10 per thread in runs of 3 consecutive worlds (a
    # thread done early takes the other's runs); step() one step at a time and step(k) land
    # on the same trajectories as single worlds.
    v = VecWorld(20, "multi-target", seed=5, threads=2)
    caps = np.zeros(20, dtype=np.uint64)
    for _ in range(30):
        caps += v.step()
    caps += v.step(10)
    for k in range(20):
        w = World("multi-target", seed=5, trial=k)
        c = w.step(40)
        assert v.pose_hashes()[k] == w.pose_hash(), f"world {k}"
        assert caps[k] == c, f"world {k}"


def test_vec_world_is_the_single_worlds_step_for_step():
    v = VecWorld(5, "multi-target", seed=11, trial=3, threads=2)
    singles = [World("multi-target", seed=11, trial=3 + k) for k in range(5)]
    v.step(40)
    for w in singles:
        w.step(40)
    poses = v.poses()
    assert poses.shape == (5, 8, 3)
    for k, w in enumerate(singles):
        assert np.array_equal(poses[k], w.poses()), f"world {k}"
        assert v.pose_hashes()[k] == w.pose_hash()
    assert v.sensors()["ir"].shape == (5, 8, 16, 3)
    assert np.array_equal(v.sensors()["distance"][2], singles[2].sensors()["distance"])
    assert np.array_equal(v.outputs()["lights"][4], singles[4].outputs()["lights"])
    assert v.tables()["follow"].shape == (5, 8, 9, 4)
    # Reset brings a world back to its own trial's start.
    v.reset(1)
    assert v.time_ms()[1] == 0 and v.time_ms()[0] == 40 * 32
    assert np.array_equal(v.poses()[1], World("multi-target", seed=11, trial=4).poses())


def test_vec_world_controls():
    v = VecWorld(2, "multi-target", seed=5)
    wheels = np.zeros((2, 8, 2), np.int64)
    mask = np.zeros((2, 8), bool)
    mask[0, 5] = True  # hold target 5 of world 0 still
    v.set_manual(wheels, mask)
    before = v.poses()[0, 5].copy()
    v.step(60)
    assert np.linalg.norm(v.poses()[0, 5, :2] - before[:2]) < 0.5
    adv = -np.ones((2, 8), np.int64)
    adv[1, 0] = 3
    v.set_advice(adv)  # targets' columns are ignored
    with pytest.raises(ValueError, match="shape"):
        v.set_advice(np.zeros((3, 8), np.int64))
    with pytest.raises(ValueError, match="action 7"):
        v.set_advice(np.full((2, 8), 7, np.int64))


def test_poses_into_a_callers_array():
    w = World("open")
    out = np.empty((w.n_robots, 3))
    got = w.poses(out=out)
    assert got is out
    assert np.array_equal(out, w.poses())
    with pytest.raises(ValueError, match="shape"):
        w.poses(out=np.empty((w.n_robots + 1, 3)))


def test_manual_place_advice_mode():
    w = World("follow-training", seed=2)
    chaser, target = 0, 1
    w.set_manual(target, (0, 0))
    start = w.poses()[target].copy()
    w.step(100)
    assert np.linalg.norm(w.poses()[target, :2] - start[:2]) < 0.5
    w.set_manual(target, (60, 60))
    w.step(50)
    assert np.linalg.norm(w.poses()[target, :2] - start[:2]) > 2.0
    w.set_manual(target, None)
    w.place(target, 80.0, 90.0, 1.0)
    p = w.poses()[target]
    assert p[0] == 80.0 and p[1] == 90.0 and abs(p[2] - 1.0) < 1e-12
    with pytest.raises(teachbots.SimError, match="not a chaser"):
        w.set_advice(target, 2)
    w.set_mode(chaser, learn_follow=True)
    assert w.mode(chaser) == (False, True)
    w.set_advice(chaser, 2)
    w.step(20)
    with pytest.raises(ValueError, match="outside -100..=100"):
        w.set_manual(chaser, (101, 0))
    with pytest.raises(IndexError, match="no robot with index 9"):
        w.place(9, 1.0, 1.0, 0.0)


def test_tables_round_trip_and_checks(tmp_path):
    w = World("follow-training")
    t = np.arange(36, dtype=np.uint8).reshape(9, 4)
    w.set_tables(0, follow=t)
    assert np.array_equal(w.follow_table(0), t)
    assert w.follow_table(1) is None  # a target has no follow table
    assert np.array_equal(w.tables()["follow"][0], t)
    assert not w.tables()["follow"][1].any()
    bad = t.copy()
    bad[3, 2] = 241
    with pytest.raises(ValueError, match=r"follow table \[3, 2\] = 241"):
        w.set_tables(0, follow=bad)
    with pytest.raises(ValueError, match=r"shape \(9, 4\)"):
        w.set_tables(0, follow=np.zeros((4, 9), np.uint8))
    path = tmp_path / "taught.json"
    teachbots.save_tables(path, avoid=w.avoid_table(0), follow=t, note="from a test")
    back = teachbots.load_tables(path)
    assert np.array_equal(back["follow"], t) and np.array_equal(back["avoid"], w.avoid_table(0))
    assert back["note"] == "from a test"
    doc = json.loads(path.read_text())
    doc["follow"]["rows"][0][0] += 1  # a changed value: the checksum no longer matches
    path.write_text(json.dumps(doc))
    with pytest.raises(teachbots.TableError, match="taught.json"):
        teachbots.load_tables(path)


def test_captures_are_consistent():
    w = World("multi-target", seed=1)
    while not w.all_captured() and w.time_ms < 300_000:
        w.step(32)
    c = w.captures()
    k = len(c["target"])
    assert all(len(v) == k for v in c.values())
    assert len(set(c["target"].tolist())) == k  # a target is captured once
    assert set(c["target"].tolist()) <= {4, 5, 6, 7}
    assert set(c["chaser"].tolist()) <= {0, 1, 2, 3}
    assert list(c["time_ms"]) == sorted(c["time_ms"])
    assert w.all_captured() == (k == 4)


def test_render_is_a_picture():
    w = World("multi-target")
    w.step(100)
    img = w.render(300)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert max(img.shape[:2]) == 300
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5


BAD = """name = "bad"
description = "a scenario with a mistake"
seed = 1

[world]
width = -5.0
height = 100.0
"""


def cli_error(args):
    """The CLI's error message (after `teachbots: error: `) for `args`."""
    exe = os.environ.get("TEACHBOTS_BIN")
    assert exe and Path(exe).exists(), "scripts/test sets TEACHBOTS_BIN to the built CLI"
    p = subprocess.run([exe, *args], capture_output=True, text=True)
    assert p.returncode == 1, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("teachbots: error: ")
    return line[len("teachbots: error: ") :]


def test_bad_scenario_file_same_message_as_the_cli(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(BAD)
    with pytest.raises(teachbots.ScenarioError) as e:
        World(str(f))
    msg = str(e.value)
    assert str(f) in msg and ":" in msg
    assert msg == cli_error(["run", str(f), "--out", str(tmp_path / "o"), "--seconds", "1"])
    f.write_text(BAD.replace("width = -5.0", "width = 150.0\nwidht = 3"))
    with pytest.raises(teachbots.ScenarioError, match="widht") as e:
        World(f)
    assert str(e.value) == cli_error(["run", str(f), "--out", str(tmp_path / "o"), "--seconds", "1"])


def test_unknown_scenario_and_a_caught_panic():
    with pytest.raises(teachbots.ScenarioError, match="unknown scenario `nowhere`"):
        World("nowhere")
    with pytest.raises(teachbots.InternalError, match="boom"):
        teachbots._core._panic_for_test("boom")
    # The interpreter is fine afterwards.
    assert World("open").n_robots >= 1


def test_place_and_random_placement_keep_out_of_a_wide_box(tmp_path):
    """A box is four segments to the simulator; inside one is still no place for a robot,
    neither at random placement nor by hand (the simulator's one test of a free spot)."""
    root = Path(__file__).resolve().parents[3]
    text = (root / "scenarios" / "multi-target.toml").read_text()
    thin = "center = [60.0, 140.0]\nsize = [30.0, 12.0]\nangle_deg = 30.0"
    assert thin in text
    f = tmp_path / "wide-box.toml"
    f.write_text(text.replace(thin, "center = [60.0, 140.0]\nsize = [70.0, 50.0]\nangle_deg = 0.0"))

    def inside(x, y):
        return abs(x - 60.0) < 35.0 and abs(y - 140.0) < 25.0

    for trial in range(30):
        w = World(f, trial=trial)
        assert not any(inside(x, y) for x, y, _ in w.poses()), f"trial {trial}"
    before = w.poses()
    with pytest.raises(teachbots.SimError, match="cannot put robot 0"):
        w.place(0, 60.0, 140.0, 0.0)
    assert np.array_equal(w.poses(), before)  # nothing moved
    w.place(0, 60.0, 140.0 - 25.0 - 10.0, 0.0)  # just below the box: free
