"""pytest for the Python module probedeform (docs/python.md), run by ctest (python_module)
with PYTHONPATH at build/python and PROBEDEFORM_BUILD at the build folder, from the
repository root: python3 -m pytest -q python/tests"""
import threading
import tracemalloc

import numpy as np
import pytest

import probedeform as pd
from cli_support import BUILD, CLI, ROOT, cli, cli_deform  # noqa: F401

TENTACLE = ROOT / "assets" / "tentacle.ply"
TENTACLE_RIG = ROOT / "assets" / "rigs" / "tentacle_swirl.json"
PARTICLES = ROOT / "assets" / "particles.ply"
PARTICLES_RIG = ROOT / "assets" / "rigs" / "particles_six.json"


@pytest.mark.parametrize("backend", ["cpu", "simd", "vulkan"])
def test_array_deform_saved_equals_cli_bytes(tmp_path, backend):
    if backend == "vulkan" and not any(device["usable"] for device in pd.devices()):
        pytest.skip("no usable Vulkan device")
    cli_deform(TENTACLE_RIG, TENTACLE, tmp_path / "cli.ply", 12.5, backend)
    points = pd.load(str(TENTACLE))
    rig = pd.Rig.load(str(TENTACLE_RIG))
    before = points["positions"]
    points["positions"] = pd.deform(rig, before, 12.5, backend=backend)
    assert not np.array_equal(points["positions"], before)  # the rig moves them
    pd.save(str(tmp_path / "python.ply"), points)
    assert (tmp_path / "python.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()


def test_points_deform_equals_cli_bytes_with_attributes(tmp_path):
    # particles.ply: velocities vx vy vz follow J, id and colours are carried.
    cli_deform(PARTICLES_RIG, PARTICLES, tmp_path / "cli.ply", 1, "cpu")
    points = pd.load(str(PARTICLES))
    deformed = pd.deform(pd.Rig.load(str(PARTICLES_RIG)), points, 1.0, backend="cpu")
    assert isinstance(deformed, pd.Points)
    assert not np.array_equal(deformed["vx"], points["vx"])  # the copy moved, not the original
    pd.save(str(tmp_path / "python.ply"), deformed)
    assert (tmp_path / "python.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()


def test_float32_is_float64_rounded_and_dtype_kept():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    p32 = pd.load(str(TENTACLE))["positions"]
    assert p32.dtype == np.float32
    d32 = pd.deform(rig, p32, 20.0, backend="cpu")
    d64 = pd.deform(rig, p32.astype(np.float64), 20.0, backend="cpu")
    assert d32.dtype == np.float32 and d64.dtype == np.float64
    assert d32.shape == d64.shape == p32.shape
    np.testing.assert_array_equal(d32, d64.astype(np.float32))


def test_memory_orders_give_the_same_result():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    p = pd.load(str(TENTACLE))["positions"].astype(np.float64)
    expected = pd.deform(rig, p, 30.0, backend="cpu")
    fortran = np.asfortranarray(p)
    wide = np.zeros((len(p), 5))
    wide[:, 1:4] = p
    doubled = np.repeat(p, 2, axis=0)[::2]
    for variant in (fortran, wide[:, 1:4], doubled):
        assert not variant.flags["C_CONTIGUOUS"]
        np.testing.assert_array_equal(pd.deform(rig, variant, 30.0, backend="cpu"), expected)
    assert pd.deform(rig, p[:0], 30.0, backend="cpu").shape == (0, 3)


def test_out_is_written_in_place_and_contiguous_float64_is_not_copied():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    base = pd.load(str(TENTACLE))["positions"].astype(np.float64)
    p = np.tile(base, (200, 1))  # 387,600 points: 9.3 MB a copy
    deformer = pd.Deformer(rig, backend="cpu")
    out = np.empty_like(p)
    result = deformer.deform(p, 12.0, out=out)
    assert result.__array_interface__["data"][0] == out.__array_interface__["data"][0]
    np.testing.assert_array_equal(out, deformer.deform(p, 12.0))

    def peak_during(points):
        tracemalloc.start()
        deformer.deform(points, 12.0, out=out)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return peak

    assert peak_during(p) < 1_000_000  # read where it lies
    assert peak_during(np.asfortranarray(p)) > p.nbytes  # the check sees a copy where there is one


def test_out_errors():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    p = np.zeros((4, 3))
    with pytest.raises(pd.InputError, match=r"^out: shares memory with points"):
        pd.deform(rig, p, out=p)
    with pytest.raises(pd.InputError, match=r"^out: expected a writeable C-contiguous \(4, 3\) float64 array"):
        pd.deform(rig, p, out=np.zeros((4, 3), np.float32))


@pytest.mark.parametrize("backend", ["cpu", "simd"])
def test_jacobian_equals_cli_write_jacobian(tmp_path, backend):
    status, err = cli("deform", TENTACLE_RIG, TENTACLE, "-o", tmp_path / "cli.ply", "--frame", 24,
                      "--backend", backend, "--write-jacobian", "J", "--quiet")
    assert status == 0, err
    written = pd.load(str(tmp_path / "cli.ply"))
    cli_jac = np.stack([written[f"J_{r}{c}"] for r in range(3) for c in range(3)], axis=1).reshape(-1, 3, 3)
    rig = pd.Rig.load(str(TENTACLE_RIG))
    p = pd.load(str(TENTACLE))["positions"].astype(np.float64)
    deformed, jac = pd.deform(rig, p, 24.0, backend=backend, jacobian=True)
    assert jac.shape == (len(p), 3, 3) and jac.dtype == np.float64
    np.testing.assert_array_equal(deformed, pd.deform(rig, p, 24.0, backend=backend))
    np.testing.assert_array_equal(jac.astype(np.float32), cli_jac)  # the file holds float32
    assert np.abs(jac - np.eye(3)).max() > 0.1  # the swirl turns them
    # J is rotation and stretch of each point's blend: never singular here.
    assert np.all(np.linalg.det(jac) > 0.1)


def test_attribute_round_trip_ply_and_vdb(tmp_path):
    points = pd.load(str(PARTICLES))
    assert points.dtypes["id"] == "int32" and points.dtypes["red"] == "uint8"
    values = points.to_dict()
    assert values["positions"].shape == (len(points), 3) and values["positions"].dtype == np.float32
    assert values["id"].dtype == np.int32 and values["red"].dtype == np.uint8
    assert set(values) == {"positions", "vx", "vy", "vz", "id", "red", "green", "blue"}

    points["red"] = 255 - values["red"]
    points["id"] = values["id"] * 2 + 1
    pd.save(str(tmp_path / "edited.ply"), points)
    again = pd.load(str(tmp_path / "edited.ply")).to_dict()
    np.testing.assert_array_equal(again["red"], 255 - values["red"])
    np.testing.assert_array_equal(again["id"], values["id"] * 2 + 1)
    np.testing.assert_array_equal(again["positions"], values["positions"])

    pd.save(str(tmp_path / "edited.vdb"), points)
    cache = pd.load(str(tmp_path / "edited.vdb"))
    assert cache.format == "vdb" and len(cache) == len(points)
    from_vdb = cache.to_dict()
    # A VDB cache orders its points by voxel: match them by id, which is unique.
    order = np.argsort(from_vdb["id"])
    expected_order = np.argsort(again["id"])
    for name in ("id", "red", "vx", "vy", "vz"):
        np.testing.assert_array_equal(from_vdb[name][order], again[name][expected_order])
    np.testing.assert_allclose(from_vdb["positions"][order], again["positions"][expected_order], atol=1e-6)


def test_errors_raise_the_cli_messages(tmp_path):
    assert all(issubclass(e, pd.Error) for e in (pd.InputError, pd.IoError, pd.UnsupportedError, pd.EnvironmentError))
    missing = tmp_path / "missing.ply"
    with pytest.raises(pd.IoError) as error:
        pd.load(str(missing))
    status, err = cli("info", missing)
    assert status == 2 and err.strip() == "probedeform: error: " + str(error.value)

    bad_rig = tmp_path / "bad.json"
    bad_rig.write_text('{"version": 1, "probes": [{"radius": "wide"}]}')
    with pytest.raises(pd.InputError) as error:
        pd.Rig.load(str(bad_rig))
    status, err = cli("deform", bad_rig, TENTACLE, "-o", tmp_path / "x.ply")
    assert status == 2 and err.strip() == "probedeform: error: " + str(error.value)
    assert str(error.value).startswith(str(bad_rig) + ": ")

    rig = pd.Rig.load(str(TENTACLE_RIG))
    with pytest.raises(pd.InputError) as error:
        pd.deform(rig, np.zeros((2, 3)), backend="gpu")
    status, err = cli("deform", TENTACLE_RIG, TENTACLE, "-o", tmp_path / "x.ply", "--backend", "gpu")
    assert status == 2 and err.strip() == "probedeform: error: " + str(error.value)

    with pytest.raises(pd.InputError, match=r"^points: expected shape \(N, 3\), got \(5, 2\)$"):
        pd.deform(rig, np.zeros((5, 2)))
    with pytest.raises(pd.InputError, match=r"^points: expected a float32 or float64 array, got int64$"):
        pd.deform(rig, np.zeros((5, 3), np.int64))
    with pytest.warns(RuntimeWarning, match=r"^points: 1 point with non-finite coordinates left unchanged"):
        kept = pd.deform(rig, np.array([[0.5, 0, 0], [np.nan, 0, 0]]), 24.0, backend="cpu")
    assert np.isnan(kept[1, 0]) and kept[1, 1] == 0 and kept[0, 0] != 0.5
    with pytest.raises(pd.InputError, match=r"^" + str(TENTACLE) + r": no vertex attribute 'nope'$"):
        pd.load(str(TENTACLE))["nope"]


def test_deform_runs_beside_other_threads():
    # The GIL is released while the backend runs: two threads deform at once and agree.
    rig = pd.Rig.load(str(TENTACLE_RIG))
    p = np.tile(pd.load(str(TENTACLE))["positions"].astype(np.float64), (50, 1))
    results = [None, None]

    def work(i):
        results[i] = pd.deform(rig, p, 7.0, backend="simd")

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_array_equal(results[0], results[1])


def test_rig_and_devices():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    assert rig.probes.names() == ["base", "tip"] and len(rig) == 2 and len(rig.probes) == 2
    assert rig.frames == (1.0, 48.0) and rig.fps == 24.0
    for device in pd.devices():
        assert set(device) == {"index", "name", "type", "api_version", "driver", "usable", "reason"}
    assert pd.deform.__doc__ and pd.load.__doc__ and pd.Points.__doc__ and pd.Rig.load.__doc__


@pytest.mark.parametrize("iterations", [1, 3])
def test_mesh_deformer_equals_cli_arap_bytes(tmp_path, iterations):
    pillar, rig_path = ROOT / "assets" / "pillar.ply", ROOT / "assets" / "rigs" / "pillar_twist.json"
    status, err = cli("deform", rig_path, pillar, "-o", tmp_path / "cli.ply", "--arap", "--iterations", iterations,
                      "--quiet")
    assert status == 0, err
    points = pd.load(str(pillar))
    assert points.faces.shape == (1968, 3) and points.faces.dtype == np.uint32
    deformer = pd.MeshDeformer(points["positions"], points.faces, pd.Rig.load(str(rig_path)), iterations=iterations)
    assert (deformer.vertex_count, deformer.triangle_count) == (986, 1968)
    moved = deformer.deform(1.0)
    assert moved.dtype == np.float32 and np.abs(moved - points["positions"]).max() > 0.1
    points["positions"] = moved
    pd.save(str(tmp_path / "python.ply"), points)
    assert (tmp_path / "python.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()


def test_mesh_deformer_errors():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    assert pd.load(str(PARTICLES)).faces.shape == (0, 3)
    vertices = np.zeros((3, 3))
    with pytest.raises(pd.InputError, match=r"^faces: triangle 0 names vertex 3 of 3$"):
        pd.MeshDeformer(vertices, np.array([[0, 1, 3]]), rig)
    with pytest.raises(pd.InputError, match=r"^stiffness: expected 1 values, one a triangle$"):
        pd.MeshDeformer(vertices, np.array([[0, 1, 2]]), rig, stiffness=np.ones(2))


def test_rig_from_dict_round_trip_and_edit():
    loaded = pd.Rig.load(str(TENTACLE_RIG))
    written = loaded.to_dict()
    assert written["probes"][1]["name"] == "tip"
    p = pd.load(str(TENTACLE))["positions"].astype(np.float64)
    same = pd.Rig.from_dict(written)
    assert same.to_dict() == written and same.path == "rig"
    np.testing.assert_array_equal(pd.deform(same, p, 20.0, backend="cpu"), pd.deform(loaded, p, 20.0, backend="cpu"))
    # An edit changes the deformation: the tip's radius halved.
    written["probes"][1]["radius"] = written["probes"][1].get("radius", 1.0) / 2
    edited = pd.Rig.from_dict(written, "edited")
    assert not np.array_equal(pd.deform(edited, p, 20.0, backend="cpu"), pd.deform(loaded, p, 20.0, backend="cpu"))
    written["probes"][0]["radius"] = "wide"
    with pytest.raises(pd.InputError, match=r"^mine: probes\[0\]\.radius: expected a number$"):
        pd.Rig.from_dict(written, "mine")


def test_ctrl_c_stops_a_long_deformation():
    import signal
    import time

    rig = pd.Rig.load(str(PARTICLES_RIG))
    p = np.random.default_rng(2).uniform(-2, 2, (8_000_000, 3))
    start = time.perf_counter()
    pd.deform(rig, p[:1_000_000], backend="cpu")
    one_batch = time.perf_counter() - start
    timer = threading.Timer(one_batch, signal.raise_signal, (signal.SIGINT,))
    timer.start()
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        pd.deform(rig, p, backend="cpu")
    timer.join()
    assert time.perf_counter() - start < 5 * one_batch  # stopped after a batch or two of eight


def test_array_attributes_vectors_equal_cli_and_normals_follow_j(tmp_path):
    cli_deform(PARTICLES_RIG, PARTICLES, tmp_path / "cli.ply", 1, "cpu")
    rig = pd.Rig.load(str(PARTICLES_RIG))
    points = pd.load(str(PARTICLES))
    v = np.stack([points["vx"], points["vy"], points["vz"]], axis=1)
    moved_points, moved = pd.deform(rig, points["positions"], attributes={"v": (v, "vector")}, backend="cpu")
    assert moved["v"].dtype == np.float32 and not np.array_equal(moved["v"], v)
    points["positions"] = moved_points
    for i, axis in enumerate("xyz"):
        points["v" + axis] = moved["v"][:, i]
    pd.save(str(tmp_path / "python.ply"), points)
    assert (tmp_path / "python.ply").read_bytes() == (tmp_path / "cli.ply").read_bytes()

    # A normal follows J^-T, scaled back to its length; a vector follows J.
    p = np.random.default_rng(3).uniform(-1, 1, (500, 3))
    n = np.random.default_rng(4).normal(size=(500, 3))
    _, jac, moved = pd.deform(rig, p, jacobian=True, backend="cpu", attributes={"n": (n, "normal"), "v": (n, "vector")})
    turned = np.einsum("pji,pj->pi", np.linalg.inv(jac), n)  # J^-T n
    turned *= (np.linalg.norm(n, axis=1) / np.linalg.norm(turned, axis=1))[:, None]
    np.testing.assert_allclose(moved["n"], turned, atol=1e-9)
    np.testing.assert_allclose(moved["v"], np.einsum("pij,pj->pi", jac, n), atol=1e-9)
    with pytest.raises(pd.InputError, match=r"^attributes: q: a quaternion takes 4 components a point, got shape "
                       r"\(500, 3\)$"):
        pd.deform(rig, p, attributes={"q": (n, "quaternion")})
    with pytest.raises(pd.InputError, match=r"^attributes: q: unknown type 'quat' \(expected point, vector, "):
        pd.deform(rig, p, attributes={"q": (n, "quat")})
    with pytest.raises(pd.InputError, match=r"^attributes: n: expected shape \(500, 3\), got \(2, 3\)$"):
        pd.deform(rig, p, attributes={"n": (n[:2], "normal")})


def test_compare_is_the_cli_compare(tmp_path):
    cli_deform(PARTICLES_RIG, PARTICLES, tmp_path / "cli.ply", 1, "cpu")
    same = pd.compare(str(PARTICLES), str(PARTICLES))
    assert same["match"] and same["position"]["max"] == 0.0
    moved = pd.compare(str(PARTICLES), str(tmp_path / "cli.ply"))
    assert not moved["match"] and moved["points"]["matched_by"] == "id"
    rest, deformed = pd.load(str(PARTICLES)), pd.load(str(tmp_path / "cli.ply"))
    assert np.array_equal(rest["id"], deformed["id"])  # the same order: the distance is per row
    distance = np.linalg.norm(deformed["positions"].astype(np.float64) - rest["positions"], axis=1)
    assert moved["position"]["max"] == pytest.approx(distance.max(), rel=1e-12)
    assert {a["name"] for a in moved["attributes"] if a["differs"]} == {"vx", "vy", "vz"}
    with pytest.raises(pd.IoError, match=r"missing\.ply: cannot open"):
        pd.compare(str(PARTICLES), str(tmp_path / "missing.ply"))


@pytest.mark.parametrize("extension", ["ply", "vdb", "xyz"])
def test_points_from_dict_round_trips(tmp_path, extension):
    source = pd.load(str(PARTICLES)).to_dict()
    if extension == "xyz":  # positions only, as doubles
        source = {"positions": source["positions"].astype(np.float64)}
    path = str(tmp_path / f"made.{extension}")
    pd.save(path, pd.Points.from_dict(source))
    back = pd.load(path).to_dict()
    assert set(back) == set(source)
    order = np.argsort(back["id"]) if "id" in back else slice(None)  # a VDB orders by voxel
    expected = np.argsort(source["id"]) if "id" in source else slice(None)
    for name, values in source.items():
        if extension == "vdb":  # VDB has no uint8: a wider type that holds every value
            assert np.can_cast(values.dtype, back[name].dtype, casting="safe"), name
        else:
            assert back[name].dtype == values.dtype, name
        if extension == "vdb" and name == "positions":  # stored voxel-relative: within a float's rounding
            np.testing.assert_allclose(back[name][order], values[expected], atol=2e-6)
        else:
            np.testing.assert_array_equal(back[name][order], values[expected], err_msg=name)


def test_points_from_dict_mesh_and_errors(tmp_path):
    tentacle = pd.load(str(TENTACLE))
    made = pd.Points.from_dict({"positions": tentacle["positions"]}, tentacle.faces)
    np.testing.assert_array_equal(made.faces, tentacle.faces)
    pd.save(str(tmp_path / "mesh.ply"), made)
    np.testing.assert_array_equal(pd.load(str(tmp_path / "mesh.ply")).faces, tentacle.faces)
    with pytest.raises(pd.InputError, match=r"^points: id: expected int8, uint8, int16, uint16, int32, uint32, "
                                            r"float32 or float64, got int64$"):
        pd.Points.from_dict({"positions": np.zeros((2, 3)), "id": np.zeros(2, np.int64)})
    with pytest.raises(pd.InputError, match=r"^cloud: mask: expected shape \(2,\)$"):
        pd.Points.from_dict({"positions": np.zeros((2, 3)), "mask": np.zeros(3)}, name="cloud")
