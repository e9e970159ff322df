"""Deforms a point file to a rig over a range of frames, one output file a frame, with its
attributes following as `probedeform deform` makes them, and the positions once more as a
NumPy array (to hand to another tool), with J at each point.

    PYTHONPATH=build/python build/python/python3 examples/python/deform_cache.py \\
        assets/rigs/tentacle_swirl.json assets/tentacle.ply out/python_tentacle --frames 12 14
"""
import argparse
from pathlib import Path

import numpy as np

import probedeform as pd

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("rig")
parser.add_argument("points", help=".ply .xyz .obj .off or .vdb")
parser.add_argument("output", help="folder: FRAME.ply is written for each frame")
parser.add_argument("--frames", type=int, nargs=2, default=(1, 1), metavar=("FIRST", "LAST"))
parser.add_argument("--backend", default="auto", help="auto, vulkan, simd or cpu")
args = parser.parse_args()

rig = pd.Rig.load(args.rig)
source = pd.load(args.points)
deformer = pd.Deformer(rig, backend=args.backend)  # the backend is chosen once
output = Path(args.output)
output.mkdir(parents=True, exist_ok=True)
rest = source["positions"].astype(np.float64)

try:
    for frame in range(args.frames[0], args.frames[1] + 1):
        frame_points = deformer.deform(source, frame)  # a deformed copy, every attribute with it
        pd.save(str(output / f"{frame:04d}.ply"), frame_points)
        moved, jacobian = deformer.deform(rest, frame, jacobian=True)  # the array alone, and J
        stretch = np.abs(np.linalg.det(jacobian))
        print(f"frame {frame}: {len(frame_points)} points, largest move "
              f"{np.linalg.norm(moved - rest, axis=1).max():.3f}, volume change "
              f"{stretch.min():.2f}..{stretch.max():.2f}")
except pd.Error as error:  # one line naming the file, as the command line prints it
    raise SystemExit(f"probedeform: error: {error}")
print(f"{deformer.backend}: {output}/")
