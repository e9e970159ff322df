"""A Houdini Python SOP that deforms its input's points with a probedeform rig at the
current frame (untested here: Houdini is not available to the tests).

Paste into a Python SOP and add a string parameter `rig` (the rig file). Houdini's Python
must find the module: put the folder holding probedeform*.so (build/python, or the install's
lib/python3/dist-packages) on PYTHONPATH in houdini.env, and build it against the Python
version Houdini ships (configure with -DPython3_EXECUTABLE=$HFS/python/bin/python3).
"""
import hou
import numpy as np

import probedeform as pd

node = hou.pwd()
geo = node.geometry()
# Cached on the node's session dictionary: the rig is read and the backend chosen once, not
# every frame.
cache = hou.session.__dict__.setdefault("probedeform_deformers", {})
rig_path = node.parm("rig").evalAsString()
deformer = cache.get((node.path(), rig_path))
if deformer is None:
    deformer = cache[(node.path(), rig_path)] = pd.Deformer(pd.Rig.load(rig_path))

positions = np.frombuffer(geo.pointFloatAttribValuesAsString("P"), dtype=np.float32).reshape(-1, 3)
try:
    deformed = deformer.deform(positions, hou.frame())
except pd.Error as error:  # the one-line message, on the node
    raise hou.NodeError(str(error))
geo.setPointFloatAttribValuesFromString("P", deformed.astype(np.float32).tobytes())
