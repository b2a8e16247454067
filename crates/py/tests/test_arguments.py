"""Arguments from Python: read-only and mistyped arrays are clear errors, integer arrays of
any dtype are converted when every value fits."""

import numpy as np
import pytest

import teachbots
from teachbots import CompactQ, Lesson, VecWorld, World

INTS = ["int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64"]


def test_poses_out_read_only_or_mistyped_is_a_value_error():
    w = World("open")
    out = np.zeros((w.n_robots, 3))
    out.flags.writeable = False
    with pytest.raises(ValueError, match="out: the array is read-only"):
        w.poses(out=out)
    assert not out.any()  # untouched
    with pytest.raises(ValueError, match="out must be a float64 array, not float32"):
        w.poses(out=np.zeros((w.n_robots, 3), np.float32))
    with pytest.raises(ValueError, match="out must be C-contiguous"):
        w.poses(out=np.zeros((w.n_robots, 6))[:, ::2])
    with pytest.raises(ValueError, match="out must be a float64 array, not list"):
        w.poses(out=[[0.0] * 3] * w.n_robots)


@pytest.mark.parametrize("dtype", INTS)
def test_advice_and_wheels_of_any_integer_dtype(dtype):
    """Another integer dtype steps the same worlds as int64 does."""
    adv = -np.ones((2, 8), np.int64)
    adv[:, :4] = [2, 3, 2, 0]
    if dtype.startswith("u"):
        adv = adv.clip(0)  # no -1 (no button) in an unsigned array; targets ignore theirs
    wheels = np.zeros((2, 8, 2), np.int64)
    wheels[1, 6] = [40, 60]
    mask = np.zeros((2, 8), bool)
    mask[1, 6] = True

    def run(a, wh):
        v = VecWorld(2, "multi-target", seed=5)
        v.set_advice(a)
        v.set_manual(wh, mask)
        v.step(40)
        return v.pose_hashes().tolist()

    assert run(adv.astype(dtype), wheels.astype(dtype)) == run(adv, wheels)


def test_integer_values_that_do_not_fit_are_refused_by_name_dtype_and_value():
    v = VecWorld(2, "multi-target", seed=5)
    big = np.zeros((2, 8), np.uint64)
    big[1, 3] = 2**63
    with pytest.raises(ValueError, match=r"actions: 9223372036854775808 at \[1, 3\] \(dtype uint64\) does not fit in int64"):
        v.set_advice(big)
    with pytest.raises(ValueError, match=r"actions must be an integer array, not float64"):
        v.set_advice(np.zeros((2, 8)))
    w = World("follow-training")
    t = np.full((9, 4), 5, np.int16)
    t[3, 2] = -1
    with pytest.raises(ValueError, match=r"follow: -1 at \[3, 2\] \(dtype int16\) does not fit in uint8"):
        w.set_tables(0, follow=t)
    t[3, 2] = 300
    with pytest.raises(ValueError, match=r"follow: 300 at \[3, 2\] \(dtype int16\) does not fit in uint8"):
        w.set_tables(0, follow=t)
    t[3, 2] = 241  # fits in uint8, above Q_MAX: the table's own check
    with pytest.raises(ValueError, match=r"follow table \[3, 2\] = 241"):
        w.set_tables(0, follow=t)


@pytest.mark.parametrize("dtype", ["int64", "int32", "uint16"])
def test_tables_of_any_integer_dtype(dtype, tmp_path):
    t = np.arange(36).reshape(9, 4)
    w = World("follow-training")
    w.set_tables(0, follow=t.astype(dtype), avoid=np.full((16, 3), 7, dtype))
    assert np.array_equal(w.follow_table(0), t) and (w.avoid_table(0) == 7).all()
    q = CompactQ(seed=1)
    q.table = t.astype(dtype)
    assert np.array_equal(q.table, t)
    a = Lesson("none", seed=2, table=t.astype(dtype))
    b = Lesson("none", seed=2, table=t.astype(np.uint8))
    assert np.array_equal(a.table, b.table)
    path = tmp_path / "t.json"
    teachbots.save_tables(path, follow=t.astype(dtype))
    assert np.array_equal(teachbots.load_tables(path)["follow"], t)
