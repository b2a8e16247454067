"""The example of examples/python runs and draws its figure; the benchmark prints its JSON."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_the_follow_learners_example_draws_its_curves(tmp_path):
    script = ROOT / "examples" / "python" / "follow_learners.py"
    assert len(script.read_text().splitlines()) <= 62
    out = tmp_path / "curves.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(script), "2", str(out)], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    lines = p.stdout.splitlines()
    assert any(l.startswith("float Q-learning:") for l in lines)
    assert any(l.startswith("brain's compact Q:") for l in lines)
    assert "expert: " in p.stdout and "like expert 9.0/9" in p.stdout


def test_the_benchmark_prints_its_keys():
    p = subprocess.run(
        [sys.executable, "-m", "teachbots.bench", "--runs", "1", "--seconds", "0.2", "--worlds", "8", "--skip-irsim"],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    names = [r["name"] for r in out["results"]]
    assert names == ["teachbots World.step() (Python, batch 1)", "teachbots VecWorld(8).step()"]
    for r in out["results"]:
        assert {"name", "robots", "worlds", "steps_per_s", "robot_steps_per_s", "realtime_factor"} <= set(r)
        assert r["robots"] == 8 and r["steps_per_s"] > 0
        assert abs(r["robot_steps_per_s"] - r["steps_per_s"] * 8 * r["worlds"]) < 1.0 * r["worlds"] * 8
    assert out["results"][1]["worlds"] == 8 and "load_avg_1_5_15_before" in out["machine"]
    assert isinstance(out["machine"]["cpu"], str) and out["machine"]["cpu"]
    assert out["results"][1]["steps_per_call"] == 1  # the figure is for step(), one step per call
    assert 0 < out["results"][1]["cpu_per_wall"] <= out["results"][1]["threads"] + 0.5
