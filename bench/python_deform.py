"""deform from Python on an (N, 3) float64 array against the same C++ deformation.

    PYTHONPATH=build/python build/python/python3 bench/python_deform.py [--points 10000000] [--backend simd]

Both run the same rig and frame on the same backend over the same points (read in place):
probedeform._deform_seconds times the C++ loop itself (the rig at the frame, deform_points
batch by batch into a buffer allocated before the clock); Python's figures are wall time around
Deformer.deform, with a new output array, and with out= (written in place). Best of
--repeats each."""
import argparse
import time
from pathlib import Path

import numpy as np

import probedeform as pd

ROOT = Path(__file__).resolve().parents[1]

parser = argparse.ArgumentParser()
parser.add_argument("--points", type=int, default=10_000_000)
parser.add_argument("--backend", default="simd")
parser.add_argument("--rig", default=str(ROOT / "assets" / "rigs" / "particles_six.json"))
parser.add_argument("--frame", type=float, default=1.0)
parser.add_argument("--repeats", type=int, default=5)
args = parser.parse_args()

rig = pd.Rig.load(args.rig)
points = np.random.default_rng(1).uniform(-2.0, 2.0, (args.points, 3))
deformer = pd.Deformer(rig, backend=args.backend)
out = np.empty_like(points)
deformer.deform(points, args.frame, out=out)  # warm: threads, pages of out


def best(run):
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


cpp = min(pd._deform_seconds(rig, points, args.frame, args.backend) for _ in range(args.repeats))
fresh = best(lambda: deformer.deform(points, args.frame))
in_place = best(lambda: deformer.deform(points, args.frame, out=out))
print(f"{args.points} points, {deformer.backend}, rig {Path(args.rig).name}, best of {args.repeats}")
print(f"C++ deform_points loop      {cpp:.3f} s")
print(f"Python deform (new array)   {fresh:.3f} s   {fresh / cpp:.3f}x")
print(f"Python deform (out=)        {in_place:.3f} s   {in_place / cpp:.3f}x")
