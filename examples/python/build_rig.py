"""Builds a rig in code, deforms a mesh with it, writes it and draws it with the command
line's `render` (the probes' axes at rest and posed).

    PYTHONPATH=build/python build/python/python3 examples/python/build_rig.py assets/tentacle.ply out/python_rig

writes out/python_rig/rig.json, deformed.ply and deformed.png. The rig is built probe by
probe (probedeform.Probe, rig.probes): a probe at the base, still, and one at the tip, keyed
to turn a full circle about the longest side over 24 frames. Each edit is checked by the
library's rig parser, as a file would be.
"""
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

# A rig needs one probe to begin with; the rest of it is added and edited in place.
rig = pd.Rig.from_dict({"blend": "lie", "weights": {"mode": "inverse", "power": 2},
                        "probes": [{"name": "base", "rest": {"position": base.tolist()}}]}, name="built rig")
rig.probes["base"].radius = size / 2
tip_probe = rig.probes.append(pd.Probe(name="tip", radius=size / 2, rest={"position": tip.tolist()}))
tip_probe.set_key(1, {"rotate": {"axis": turn_axis, "degrees": 0}})
tip_probe.set_key(24, {"rotate": {"axis": turn_axis, "degrees": 360}})
rig.save(str(folder / "rig.json"))

mesh["positions"] = pd.deform(rig, mesh["positions"], 6.0)  # a quarter turn
pd.save(str(folder / "deformed.ply"), mesh)
print(f"{rig}: frames {rig.frames}, {len(mesh)} points moved up to "
      f"{np.linalg.norm(mesh['positions'] - rest, axis=1).max():.3f}")

cli = Path(__file__).resolve().parents[2] / "build" / "src" / "probedeform"
subprocess.run([str(cli), "render", source, "--rig", str(folder / "rig.json"), "--frame", "6",
                "-o", str(folder / "deformed.png")], check=True)
