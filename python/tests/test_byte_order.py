"""Arrays in a non-native byte order or memory order are converted (never read as raw bytes),
or refused with one line: each result compared with the same values in native order."""
import numpy as np
import pytest

import probedeform as pd
from cli_support import ASSETS, RIGS

TENTACLE_RIG = RIGS / "tentacle_swirl.json"
SWAPPED = ">" if np.little_endian else "<"


def swapped(a):
    """The same values stored in the other byte order."""
    out = a.astype(a.dtype.newbyteorder(SWAPPED))
    assert not out.dtype.isnative and np.array_equal(out, a)
    return out


@pytest.fixture(scope="module")
def rig():
    return pd.Rig.load(str(TENTACLE_RIG))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_positions_in_the_other_byte_order_and_strided(rig, dtype):
    p = np.random.default_rng(1).uniform(-1, 3, (300, 3)).astype(dtype)
    expected = pd.deform(rig, p, 20.0, backend="cpu")
    for variant in (swapped(p), np.asfortranarray(swapped(p)), swapped(np.repeat(p, 2, axis=0))[::2]):
        moved = pd.deform(rig, variant, 20.0, backend="cpu")
        assert moved.dtype == np.dtype(dtype) and moved.dtype.isnative
        np.testing.assert_array_equal(moved, expected)
    moved, jac = pd.deform(rig, swapped(p), 20.0, backend="cpu", jacobian=True, mask=swapped(np.full(300, 0.5)))
    np.testing.assert_array_equal(moved, pd.deform(rig, p, 20.0, backend="cpu", mask=np.full(300, 0.5)))


def test_attributes_in_the_other_byte_order(rig):
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 3, (200, 3))
    v = rng.normal(size=(200, 3)).astype(np.float32)
    q = rng.normal(size=(200, 4))
    ids = np.arange(200, dtype=np.int16)
    native = pd.deform(rig, p, 20.0, backend="cpu", attributes={"v": v, "orient": q, "id": ids})[1]
    other = pd.deform(rig, p, 20.0, backend="cpu",
                      attributes={"v": swapped(v), "orient": swapped(q)[::-1][::-1], "id": swapped(ids)})[1]
    for name in ("v", "orient", "id"):
        assert other[name].dtype == native[name].dtype and other[name].dtype.isnative
        np.testing.assert_array_equal(other[name], native[name])
    assert not np.array_equal(native["orient"], q)


def test_mesh_and_files_in_the_other_byte_order(tmp_path, rig):
    points = pd.load(str(ASSETS / "pillar.ply"))
    v, f = points["positions"], points.faces
    pillar_rig = pd.Rig.load(str(RIGS / "pillar_twist.json"))
    expected = pd.MeshDeformer(v, f, pillar_rig).deform(1.0)
    moved = pd.MeshDeformer(swapped(v), swapped(f.astype(np.int32)), pillar_rig).deform(1.0)
    assert moved.dtype == np.float32
    np.testing.assert_array_equal(moved, expected)
    values = {"positions": swapped(v.astype(np.float64)), "id": swapped(np.arange(len(v), dtype=np.uint16))}
    pd.save(str(tmp_path / "swapped.ply"), pd.Points.from_dict(values))
    back = pd.load(str(tmp_path / "swapped.ply"))
    np.testing.assert_array_equal(back["positions"], v.astype(np.float64))
    np.testing.assert_array_equal(back["id"], np.arange(len(v)))


def test_refused_with_one_line(rig):
    p = np.zeros((4, 3))
    with pytest.raises(pd.InputError, match=r"^points: expected a float32 or float64 array, got float16$"):
        pd.deform(rig, p.astype(np.float16))
    with pytest.raises(pd.InputError, match=r"^out: expected a writeable C-contiguous \(4, 3\) float64 array, got "
                                            r"\(4, 3\) >f8$"):
        pd.deform(rig, p, out=np.zeros((4, 3), dtype=">f8"))
    with pytest.raises(pd.InputError, match=r"^out: expected a writeable C-contiguous \(4, 3\) float64 array, got "
                                            r"\(4, 3\) float64$"):
        pd.deform(rig, p, out=np.zeros((3, 4)).T)
    with pytest.raises(pd.InputError, match=r"^attributes: pivot: expected int8, uint8, int16, uint16, int32, "
                                            r"uint32, float32 or float64, got >i8$"):
        pd.deform(rig, p, attributes={"pivot": (np.zeros((4, 3), dtype=">i8"), "point")})
