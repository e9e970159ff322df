"""Typed and Gaussian-splat attributes beside an array's positions: each compared with the
command line's output on a PLY file holding the same values."""
import numpy as np
import pytest

import probedeform as pd
from cli_support import ASSETS, RIGS, cli_deform

SPLATS, SPLATS_RIG = ASSETS / "splats.ply", RIGS / "splats_twist.json"
TENTACLE_RIG = RIGS / "tentacle_swirl.json"


def columns(points, name, count):
    return np.stack([points[f"{name}_{c}"] for c in range(count)], axis=1)


@pytest.mark.parametrize("backend", ["cpu", "simd"])
def test_quaternion_point_matrix_equal_cli(tmp_path, backend):
    rng = np.random.default_rng(11)
    n = 700
    p = rng.uniform(-1, 3, (n, 3)).astype(np.float32)
    orient = rng.normal(size=(n, 4)).astype(np.float32)
    orient /= np.linalg.norm(orient, axis=1)[:, None]
    pivot = rng.uniform(-1, 3, (n, 3))  # float64
    transform = rng.normal(size=(n, 3, 3)).astype(np.float32)
    wxyz = rng.normal(size=(n, 4))
    cd = rng.uniform(0, 1, n).astype(np.float32)
    values = {"positions": p, "Cd": cd}
    for name, array in (("orient", orient), ("pivot", pivot), ("transform", transform.reshape(n, 9)), ("q", wxyz)):
        for c in range(array.shape[1]):
            values[f"{name}_{c}"] = array[:, c]
    pd.save(str(tmp_path / "in.ply"), pd.Points.from_dict(values))
    cli_deform(TENTACLE_RIG, tmp_path / "in.ply", tmp_path / "cli.ply", 20, backend, "--attribute", "pivot=point",
               "--attribute", "q=quaternion-wxyz")
    expected = pd.load(str(tmp_path / "cli.ply"))
    # orient and transform by their Houdini names, the others typed; Cd is none by name.
    moved, attributes = pd.deform(pd.Rig.load(str(TENTACLE_RIG)), p, 20.0, backend=backend,
                                  attributes={"orient": orient, "pivot": (pivot, "point"), "transform": transform,
                                              "q": (wxyz, "quaternion-wxyz"), "Cd": cd})
    assert list(attributes) == ["orient", "pivot", "transform", "q", "Cd"]
    np.testing.assert_array_equal(moved, expected["positions"])
    assert attributes["transform"].shape == (n, 3, 3) and attributes["transform"].dtype == np.float32
    assert attributes["pivot"].dtype == np.float64 and attributes["orient"].dtype == np.float32
    for name, count, given in (("orient", 4, orient), ("pivot", 3, pivot), ("q", 4, wxyz)):
        assert not np.array_equal(attributes[name], given)
        np.testing.assert_array_equal(attributes[name], columns(expected, name, count))
    np.testing.assert_array_equal(attributes["transform"].reshape(n, 9), columns(expected, "transform", 9))
    assert not np.array_equal(attributes["transform"], transform)
    np.testing.assert_array_equal(attributes["Cd"], cd)
    # The pivot is deformed as a point: where it is the position, it lands on the position.
    _, same = pd.deform(pd.Rig.load(str(TENTACLE_RIG)), pivot, 20.0, backend="cpu",
                        attributes={"pivot": (pivot, "point")})
    np.testing.assert_array_equal(same["pivot"], pd.deform(pd.Rig.load(str(TENTACLE_RIG)), pivot, 20.0, backend="cpu"))


def test_rig_attribute_types_apply_to_bare_arrays():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    d = rig.to_dict()
    d["attributes"] = {"aim": "vector"}
    typed = pd.Rig.from_dict(d)
    p = np.random.default_rng(2).uniform(-1, 3, (50, 3))
    a = np.random.default_rng(3).normal(size=(50, 3))
    _, by_rig = pd.deform(typed, p, 20.0, backend="cpu", attributes={"aim": a})
    _, given = pd.deform(rig, p, 20.0, backend="cpu", attributes={"aim": (a, "vector")})
    _, plain = pd.deform(rig, p, 20.0, backend="cpu", attributes={"aim": a})
    np.testing.assert_array_equal(by_rig["aim"], given["aim"])
    np.testing.assert_array_equal(plain["aim"], a)  # none by name
    assert not np.array_equal(given["aim"], a)


@pytest.mark.parametrize("backend", ["cpu", "simd"])
def test_splat_arrays_and_loaded_splats_equal_cli(tmp_path, backend):
    cli_deform(SPLATS_RIG, SPLATS, tmp_path / "cli.ply", 1, backend)
    expected = pd.load(str(tmp_path / "cli.ply"))
    scene = pd.load(str(SPLATS))
    rig = pd.Rig.load(str(SPLATS_RIG))
    # The scene as loaded: the CLI's bytes.
    pd.save(str(tmp_path / "python.ply"), pd.deform(rig, scene, 1.0, backend=backend))
    assert (tmp_path / "python.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()
    # The same splats as arrays.
    arrays = {"N": np.stack([scene["nx"], scene["ny"], scene["nz"]], axis=1), "scale": columns(scene, "scale", 3),
              "rot": columns(scene, "rot", 4), "f_rest": columns(scene, "f_rest", 45),
              "opacity": scene["opacity"]}
    moved, attributes = pd.deform(rig, scene["positions"], 1.0, backend=backend, attributes=arrays)
    np.testing.assert_array_equal(moved, expected["positions"])
    for name, count in (("scale", 3), ("rot", 4), ("f_rest", 45)):
        assert not np.array_equal(attributes[name], arrays[name])
        np.testing.assert_array_equal(attributes[name], columns(expected, name, count))
    np.testing.assert_array_equal(attributes["N"], np.stack([expected["nx"], expected["ny"], expected["nz"]], axis=1))
    np.testing.assert_array_equal(attributes["opacity"], scene["opacity"])
    # splats off (--splats off): scale and rot are carried.
    _, off = pd.Deformer(rig, backend=backend, splats=False).deform(scene["positions"], 1.0, attributes=arrays)
    np.testing.assert_array_equal(off["rot"], arrays["rot"])


def test_typed_attributes_with_a_mask_equal_cli(tmp_path):
    rig = pd.Rig.load(str(TENTACLE_RIG)).to_dict()
    rig["weights"]["mask"] = "m"
    (tmp_path / "rig.json").write_text(__import__("json").dumps(rig))
    rng = np.random.default_rng(5)
    p, q, m = rng.uniform(-1, 3, (300, 3)), rng.normal(size=(300, 4)), rng.uniform(0, 1, 300)
    values = {"positions": p, "m": m, **{f"orient_{c}": q[:, c] for c in range(4)}}
    pd.save(str(tmp_path / "in.ply"), pd.Points.from_dict(values))
    cli_deform(tmp_path / "rig.json", tmp_path / "in.ply", tmp_path / "cli.ply", 20, "cpu")
    expected = pd.load(str(tmp_path / "cli.ply"))
    moved, attributes = pd.deform(pd.Rig.load(str(tmp_path / "rig.json")), p, 20.0, backend="cpu", mask=m,
                                  attributes={"orient": q})
    np.testing.assert_array_equal(moved, expected["positions"])
    np.testing.assert_array_equal(attributes["orient"], columns(expected, "orient", 4))


def test_typed_attribute_errors():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    p = np.zeros((4, 3))
    with pytest.raises(pd.InputError, match=r"^attributes: orient: a quaternion takes 4 components a point, got "
                                            r"shape \(4, 3\)$"):
        pd.deform(rig, p, attributes={"orient": np.zeros((4, 3))})
    with pytest.raises(pd.InputError, match=r"^attributes: t: a matrix takes 9 or 16 components a point, got shape "
                                            r"\(4, 2, 2\)$"):
        pd.deform(rig, p, attributes={"t": (np.zeros((4, 2, 2)), "matrix")})
    with pytest.raises(pd.InputError, match=r"^attributes: orient: expected shape \(4, 4\), got \(3, 4\)$"):
        pd.deform(rig, p, attributes={"orient": np.zeros((3, 4))})
    with pytest.raises(pd.InputError, match=r"^attributes: x: the name is the positions' \(give them as points\)$"):
        pd.deform(rig, p, attributes={"x": np.zeros(4)})
    with pytest.raises(pd.InputError, match=r"^attributes: c: expected an array or \(array, 'TYPE'\)$"):
        pd.deform(rig, p, attributes={"c": (np.zeros(4), "none", 1)})
