"""CPU time (all threads) and wall time per robot-step: one World against batches of worlds.

`python examples/python/vec_cache_probe.py [world vec1 vec2 vec1k20 vec2k20 vec16 vec16k20
vec1w list16 list256]`: the median of 3 runs of 1.5 s each. CPU time per robot-step does not
depend much on the machine's load, so it shows what the caches cost: a world stepped once in
turn among 256 (`vec1`, `list256`) against one world (`world`) or 16 (`vec16`, `list16`).
"""
import time, os, sys, statistics
from teachbots import World, VecWorld

def measure(label, fn, robot_steps_per_call, secs=1.5, reps=3):
    fn()
    out = []
    for _ in range(reps):
        n = 0; w0 = time.perf_counter(); c0 = time.process_time()
        while time.perf_counter() - w0 < secs:
            for _ in range(8): fn()
            n += 8
        w = time.perf_counter() - w0; c = time.process_time() - c0
        out.append((n*robot_steps_per_call/w, c/(n*robot_steps_per_call)*1e9, w/(n*robot_steps_per_call)*1e9))
    rs = statistics.median(o[0] for o in out); cpu = statistics.median(o[1] for o in out)
    print(f"{label:40s} wall {rs:12,.0f} robot-steps/s  cpu {cpu:7.0f} ns/robot-step  load {os.getloadavg()[0]:.1f}", flush=True)

which = sys.argv[1:] or ["world", "vec1", "vec2", "vec1k20", "vec16", "vec2k20"]
w = World("multi-target", seed=1); w.step(100)
for x in which:
    if x == "world":
        measure("World.step()", w.step, 8)
    elif x == "vec1":
        v = VecWorld(256, "multi-target", seed=1, threads=1); v.step(100)
        measure("VecWorld(256,t=1).step()", v.step, 256*8)
    elif x == "vec2":
        v = VecWorld(256, "multi-target", seed=1, threads=2); v.step(100)
        measure("VecWorld(256,t=2).step()", v.step, 256*8)
    elif x == "vec1k20":
        v = VecWorld(256, "multi-target", seed=1, threads=1); v.step(100)
        measure("VecWorld(256,t=1).step(20)", lambda: v.step(20), 256*8*20)
    elif x == "vec2k20":
        v = VecWorld(256, "multi-target", seed=1, threads=2); v.step(100)
        measure("VecWorld(256,t=2).step(20)", lambda: v.step(20), 256*8*20)
    elif x == "list256":
        ws = [World("multi-target", seed=1, trial=k) for k in range(256)]
        for q in ws: q.step(100)
        def f():
            for q in ws: q.step()
        measure("256 x World.step() round-robin", f, 256*8)
    elif x == "list16":
        ws = [World("multi-target", seed=1, trial=k) for k in range(16)]
        for q in ws: q.step(100)
        def f():
            for q in ws: q.step()
        measure("16 x World.step() round-robin", f, 16*8)
    elif x == "vec16k20":
        v = VecWorld(16, "multi-target", seed=1, threads=1); v.step(100)
        measure("VecWorld(16,t=1).step(20)", lambda: v.step(20), 16*8*20)
    elif x == "vec1w":
        v = VecWorld(1, "multi-target", seed=1, threads=1); v.step(100)
        measure("VecWorld(1,t=1).step()", v.step, 8)
    elif x == "vec16":
        v = VecWorld(16, "multi-target", seed=1, threads=1); v.step(100)
        measure("VecWorld(16,t=1).step()", v.step, 16*8)
