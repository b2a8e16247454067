"""``python -m teachbots.bench``: the same 8-robot world three ways, as JSON.

* ``teachbots World.step()`` — the paper's 4 v 4 (``multi-target``: 2 x 2 m, four obstacles,
  4 chasers and 4 targets, each with four distance sensors of three rays and IR, their brains
  running), one ``step()`` call from Python per control step (32 ms);
* ``IR-SIM 2.12`` — an equivalent world in IR-SIM (``pip install ir-sim==2.12.*``): the same
  arena, obstacles, robot count, body radius, top speed and 32 ms step, each robot with a
  12-beam lidar over its front half-plane reaching 15 cm past its body (our four distance
  sensors are 12 rays over ±90°, 15 cm), ``contact`` collisions and a drive lag. What IR-SIM
  does not have: IR transmitters and receivers (no target locator, no captures) and an
  onboard brain, so its robots drive straight to random goals (its ``dash`` behaviour with
  ``wander``, its cheapest moving one; RVO avoidance costs it about 1.6 times as much);
* ``teachbots VecWorld(256)`` — 256 such worlds stepped together across the machine's cores.

Each figure is the median of ``--runs`` timed runs of ``--seconds`` each (after a warm-up).
Keys per result: ``name``, ``robots`` (per world), ``worlds``, ``steps_per_s`` (calls of
``step``: each advances every world by one control step), ``robot_steps_per_s`` (robots ×
worlds × steps per second), ``realtime_factor`` (simulated seconds per wall-clock second,
summed over the worlds); the VecWorld result also has ``threads``,
``cpu_per_wall`` (the process's CPU seconds per wall second, median over the runs) and
``steps_per_call`` (1: the figure is for ``step()``, one control step of every world per call). ``machine`` gives the
processor (Linux's ``/proc/cpuinfo``), the cores and the load average before and after: figures
from different machines do not compare.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import sys
import tempfile
import time

from . import VecWorld, World

STEP_S = 0.032  # the control step of multi-target (and of the IR-SIM world below)

IRSIM_WORLD = """\
world:
  height: 2.0
  width: 2.0
  step_time: 0.032
  sample_time: 0.032
  collision_mode: contact
  drive_tau: 0.064

robot:
  - number: 8
    distribution: {name: random, range_low: [0.1, 0.1, -3.14], range_high: [1.9, 1.9, 3.14], min_distance: 0.12}
    kinematics: {name: diff}
    shape: {name: circle, radius: 0.037}
    vel_max: [0.13, 4.9]
    vel_min: [-0.13, -4.9]
    behavior: {name: dash, wander: true, range_low: [0.15, 0.15, -3.14], range_high: [1.85, 1.85, 3.14]}
    sensors:
      - name: lidar2d
        range_min: 0.0
        range_max: 0.187
        angle_range: 3.1416
        number: 12
        noise: true
        std: 0.005

obstacle:
  - shape: {name: rectangle, length: 0.30, width: 0.12}
    state: [0.60, 1.40, 0.5236]
  - shape: {name: rectangle, length: 0.12, width: 0.36}
    state: [1.45, 0.55, 0.0]
  - shape: {name: circle, radius: 0.08}
    state: [0.55, 0.50, 0.0]
  - shape: {name: circle, radius: 0.10}
    state: [1.40, 1.45, 0.0]
"""


def _timed(step, seconds: float) -> tuple[int, float]:
    """Call ``step()`` in batches until ``seconds`` have passed; (calls, elapsed)."""
    n, t0, batch = 0, time.perf_counter(), 64
    while True:
        for _ in range(batch):
            step()
        n += batch
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return n, dt
        batch = min(batch * 2, 8192)


def _result(name: str, robots: int, worlds: int, rates: list[float]) -> dict:
    sps = statistics.median(rates)
    return {
        "name": name,
        "robots": robots,
        "worlds": worlds,
        "steps_per_s": round(sps, 1),
        "robot_steps_per_s": round(sps * robots * worlds, 1),
        "realtime_factor": round(sps * worlds * STEP_S, 1),
        "runs": [round(r, 1) for r in rates],
    }


def bench_world(runs: int, seconds: float) -> dict:
    w = World("multi-target", seed=1)
    _timed(w.step, min(seconds, 0.5))
    rates = []
    for _ in range(runs):
        n, dt = _timed(w.step, seconds)
        rates.append(n / dt)
    return _result("teachbots World.step() (Python, batch 1)", w.n_robots, 1, rates)


def bench_vec(runs: int, seconds: float, n: int, threads: int | None) -> dict:
    v = VecWorld(n, "multi-target", seed=1, threads=threads)
    _timed(v.step, min(seconds, 0.5))
    rates, cpu = [], []
    for _ in range(runs):
        c0 = os.times()
        k, dt = _timed(v.step, seconds)
        c1 = os.times()
        rates.append(k / dt)
        cpu.append((c1.user - c0.user + c1.system - c0.system) / dt)
    r = _result(f"teachbots VecWorld({n}).step()", v.n_robots, n, rates)
    r["threads"] = v.threads
    # The process's CPU seconds per wall second (all threads): at most `threads`; below it,
    # the threads waited (for each other, or for a core the host or another job held).
    r["cpu_per_wall"] = round(statistics.median(cpu), 2)
    # step() is step(1): every call advances every world by one control step (each world
    # stepped once before the next is, so its data is cold; step(k) would step a world k
    # times in a row, which is faster and not what this figure is).
    r["steps_per_call"] = 1
    return r


def bench_irsim(runs: int, seconds: float) -> dict:
    # IR-SIM (and matplotlib under it) print to stdout; the JSON owns stdout, so they go to
    # stderr, and matplotlib gets a backend without a display.
    os.environ.setdefault("MPLBACKEND", "Agg")
    with contextlib.redirect_stdout(sys.stderr):
        return _bench_irsim(runs, seconds)


def _bench_irsim(runs: int, seconds: float) -> dict:
    try:
        import irsim
    except ImportError as e:
        raise SystemExit(
            "the IR-SIM comparison needs IR-SIM 2.12: pip install 'ir-sim==2.12.*' "
            "(or pass --skip-irsim)"
        ) from e
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "teachbots_8_robots.yaml")
        with open(path, "w") as f:
            f.write(IRSIM_WORLD)
        env = irsim.make(path, display=False, headless=True, log_level="WARNING", seed=1)
        robots = len(env.robot_list)
        _timed(env.step, min(seconds, 0.5))
        rates = []
        for _ in range(runs):
            n, dt = _timed(env.step, seconds)
            rates.append(n / dt)
        env.end(0)
    r = _result(f"IR-SIM {irsim.__version__} env.step()", robots, 1, rates)
    return r


def _cpu() -> str:
    """The processor's model name (Linux), else what ``platform`` knows."""
    with contextlib.suppress(OSError):
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    import platform

    return platform.processor() or platform.machine()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m teachbots.bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs per figure (median)")
    ap.add_argument("--seconds", type=float, default=2.0, help="length of each timed run")
    ap.add_argument("--worlds", type=int, default=256, help="worlds of the VecWorld figure")
    ap.add_argument("--threads", type=int, default=None, help="VecWorld threads (default: all cores)")
    ap.add_argument("--skip-irsim", action="store_true", help="leave IR-SIM out")
    ap.add_argument(
        "--count-steps",
        type=int,
        metavar="N",
        help="no timing, no JSON: 100 warm-up steps, then N step() calls (World, or VecWorld(--worlds) "
        "on one thread with --vec), for instruction counts under valgrind --tool=callgrind",
    )
    ap.add_argument("--vec", action="store_true", help="with --count-steps: the VecWorld")
    a = ap.parse_args(argv)
    if a.runs < 1 or a.seconds <= 0 or a.worlds < 1:
        ap.error("--runs, --seconds and --worlds must be positive")
    if a.count_steps is not None:
        w = VecWorld(a.worlds, "multi-target", seed=1, threads=1) if a.vec else World("multi-target", seed=1)
        w.step(100)
        for _ in range(a.count_steps):
            w.step()
        return 0
    load0 = os.getloadavg()
    results = [bench_world(a.runs, a.seconds)]
    if not a.skip_irsim:
        results.append(bench_irsim(a.runs, a.seconds))
    results.append(bench_vec(a.runs, a.seconds, a.worlds, a.threads))
    out = {
        "machine": {
            "cpu": _cpu(),
            "cores": os.cpu_count(),
            "load_avg_1_5_15_before": [round(x, 2) for x in load0],
            "load_avg_1_5_15_after": [round(x, 2) for x in os.getloadavg()],
            "python": sys.version.split()[0],
        },
        "median_of_runs": a.runs,
        "seconds_per_run": a.seconds,
        "results": results,
    }
    bars = {"vec_robot_steps_per_s": results[-1]["robot_steps_per_s"], "vec_bar": 1_000_000}
    bars["vec_ok"] = bars["vec_robot_steps_per_s"] >= bars["vec_bar"]
    if not a.skip_irsim:
        ratio = results[0]["steps_per_s"] / results[1]["steps_per_s"]
        bars.update({"python_vs_irsim": round(ratio, 1), "python_vs_irsim_bar": 100, "python_ok": ratio >= 100})
    out["bars"] = bars
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
