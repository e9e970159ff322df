"""Builds a rig in code, deforms a mesh with it, writes it and draws it with the command
line's `render` (the probes' axes at rest and posed).

    PYTHONPATH=build/python build/python/python3 examples/python/build_rig.py assets/tentacle.ply out/python_rig

writes out/python_rig/rig.json, deformed.ply and deformed.png. The rig is the dict its JSON
file holds (docs/rig.md): a probe at the base, still, and one at the tip turning a full
circle about the longest side over 24 frames.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import probedeform as pd

source, folder = sys.argv[1], Path(sys.argv[2])
folder.mkdir(parents=True, exist_ok=True)
mesh = pd.load(source)
rest = mesh["positions"].astype(np.float64)
low, high = rest.min(axis=0), rest.max(axis=0)
size = float(np.linalg.norm(high - low))
axis = int(np.argmax(high - low))  # the probes sit at either end of the longest side
centre = (low + high) / 2
base, tip = centre.copy(), centre.copy()
base[axis], tip[axis] = low[axis], high[axis]
turn_axis = [1.0 if k == axis else 0.0 for k in range(3)]

rig = pd.Rig.from_dict({
    "version": 1,
    "blend": "lie",
    "weights": {"mode": "inverse", "power": 2},
    "probes": [
        {"name": "base", "radius": size / 2, "rest": {"position": base.tolist()}},
        {"name": "tip", "radius": size / 2, "rest": {"position": tip.tolist()},
         "keys": [{"frame": 1, "pose": {"rotate": {"axis": turn_axis, "degrees": 0}}},
                  {"frame": 24, "pose": {"rotate": {"axis": turn_axis, "degrees": 360}}}]},
    ],
}, name="built rig")
(folder / "rig.json").write_text(json.dumps(rig.to_dict(), indent=2))

mesh["positions"] = pd.deform(rig, mesh["positions"], 6.0)  # a quarter turn
pd.save(str(folder / "deformed.ply"), mesh)
print(f"{rig}: frames {rig.frames}, {len(mesh)} points moved up to "
      f"{np.linalg.norm(mesh['positions'] - rest, axis=1).max():.3f}")

cli = Path(__file__).resolve().parents[2] / "build" / "src" / "probedeform"
subprocess.run([str(cli), "render", source, "--rig", str(folder / "rig.json"), "--frame", "6",
                "-o", str(folder / "deformed.png")], check=True)
