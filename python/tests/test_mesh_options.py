"""MeshDeformer's iterations per call and its weights option, compared with the command
line's --arap and with the probes' own transforms computed here in NumPy."""
import json

import numpy as np
import pytest

import probedeform as pd
from cli_support import ASSETS, RIGS, cli

PILLAR, PILLAR_RIG = ASSETS / "pillar.ply", RIGS / "pillar_twist.json"


def cli_arap(tmp_path, rig, iterations, name):
    status, err = cli("deform", rig, PILLAR, "-o", tmp_path / name, "--arap", "--iterations", iterations, "--quiet")
    assert status == 0, err
    return pd.load(str(tmp_path / name))["positions"]


def test_iterations_per_call_equal_cli(tmp_path):
    points = pd.load(str(PILLAR))
    deformer = pd.MeshDeformer(points["positions"], points.faces, pd.Rig.load(str(PILLAR_RIG)))
    three = deformer.deform(1.0, iterations=3)
    np.testing.assert_array_equal(three, cli_arap(tmp_path, PILLAR_RIG, 3, "three.ply"))
    once = deformer.deform(1.0)  # the constructor's 1: no state kept from the call before
    np.testing.assert_array_equal(once, cli_arap(tmp_path, PILLAR_RIG, 1, "one.ply"))
    assert not np.array_equal(once, three)
    with pytest.raises(pd.InputError, match=r"^iterations: expected a whole number >= 1, got 0$"):
        deformer.deform(1.0, iterations=0)


def test_harmonic_weights_equal_cli_with_a_harmonic_rig(tmp_path):
    text = json.loads(PILLAR_RIG.read_text())
    text["weights"]["mode"] = "harmonic"
    (tmp_path / "harmonic.json").write_text(json.dumps(text))
    points = pd.load(str(PILLAR))
    rig = pd.Rig.load(str(PILLAR_RIG))
    harmonic = pd.MeshDeformer(points["positions"], points.faces, rig, weights="harmonic").deform(1.0)
    np.testing.assert_array_equal(harmonic, cli_arap(tmp_path, tmp_path / "harmonic.json", 1, "harmonic.ply"))
    distance = pd.MeshDeformer(points["positions"], points.faces, rig, weights="distance").deform(1.0)
    np.testing.assert_array_equal(distance, cli_arap(tmp_path, PILLAR_RIG, 1, "distance.ply"))
    assert not np.array_equal(harmonic, distance)
    with pytest.raises(pd.InputError, match=r"^weights: 'distance', but .*harmonic\.json has harmonic weights"):
        pd.MeshDeformer(points["positions"], points.faces, pd.Rig.load(str(tmp_path / "harmonic.json")),
                        weights="distance")


def probe_transform(probe):
    """A = M M0^-1 of a still probe whose pose is rig.md's rotate (about the rest centre) and translate."""
    rest = probe.rest
    pose = probe.pose
    axis = np.array(pose["rotate"]["axis"], float)
    angle = np.radians(pose["rotate"]["degrees"])
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    centre = rest[:3, 3]
    a = np.eye(4)
    a[:3, :3] = r
    a[:3, 3] = centre - r @ centre + np.array(pose.get("translate", [0, 0, 0]))
    return a


def test_given_weights_are_used_as_they_are():
    points = pd.load(str(PILLAR))
    rig = pd.Rig.load(str(PILLAR_RIG))
    v = points["positions"].astype(np.float64)
    onehot = np.zeros((len(v), 2))
    onehot[:, 1] = 1.0  # every vertex follows "top" alone
    moved = pd.MeshDeformer(v, points.faces, rig, arap=False, weights=onehot).deform(1.0)
    a = probe_transform(rig.probes["top"])
    np.testing.assert_allclose(moved, v @ a[:3, :3].T + a[:3, 3], atol=1e-12)
    # Half and half differs from both probes and from the rig's own weights.
    half = pd.MeshDeformer(v, points.faces, rig, arap=False, weights=np.full((len(v), 2), 0.5)).deform(1.0)
    own = pd.MeshDeformer(v, points.faces, rig, arap=False).deform(1.0)
    assert not np.allclose(half, moved) and not np.allclose(half, own) and not np.allclose(half, v)
    # The rig's inverse weights (math.md "Weights": s r / d^2, normalised) computed here give
    # what the rig's own weights give, vertex by vertex.
    centres = np.array([p.rest[:3, 3] for p in rig.probes])
    d = np.linalg.norm(v[:, None, :] - centres[None], axis=2)
    near = d < 1e-12 * np.array([p.radius for p in rig.probes])
    w = np.array([p.strength * p.radius for p in rig.probes]) / np.where(near, 1.0, d) ** 2
    alone = near.any(axis=1)
    w[alone] = near[alone]  # a vertex at a centre takes that probe alone
    w /= w.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(pd.MeshDeformer(v, points.faces, rig, arap=False, weights=w).deform(1.0), own,
                               atol=1e-12)
    # The solve takes them too (its constraints stay the probes').
    solved = pd.MeshDeformer(v, points.faces, rig, weights=onehot).deform(1.0)
    assert np.isfinite(solved).all() and not np.allclose(solved, pd.MeshDeformer(v, points.faces, rig).deform(1.0))


def test_weights_errors():
    points = pd.load(str(PILLAR))
    rig = pd.Rig.load(str(PILLAR_RIG))
    v, f = points["positions"], points.faces
    with pytest.raises(pd.InputError, match=r"^weights: expected 'harmonic', 'distance' or an \(N, P\) array, got "
                                            r"'heat'$"):
        pd.MeshDeformer(v, f, rig, weights="heat")
    with pytest.raises(pd.InputError, match=r"^weights: expected 'harmonic', 'distance' or an array of shape "
                                            r"\(986, 2\) \(a weight per vertex and probe\), got \(986, 3\)$"):
        pd.MeshDeformer(v, f, rig, weights=np.ones((986, 3)))
    bad = np.ones((986, 2))
    bad[5, 1] = np.inf
    with pytest.raises(pd.InputError, match=r"^weights: vertex 5, probe 1: expected a finite number$"):
        pd.MeshDeformer(v, f, rig, weights=bad)
