"""Rig.probes as editable Probe objects, and to_dict / from_dict / save: every result is
compared with the same rig read from a JSON file by Rig.load or by the command line."""
import json

import numpy as np
import pytest

import probedeform as pd
from cli_support import ASSETS, RIGS, cli_deform

TENTACLE_RIG = RIGS / "tentacle_swirl.json"
POINTS = np.random.default_rng(7).uniform(-1, 3, (400, 3))


def deformed(rig, frame=20.0):
    return pd.deform(rig, POINTS, frame, backend="cpu")


def file_rig(tmp_path, text, name="rig.json"):
    path = tmp_path / name
    path.write_text(json.dumps(text) if isinstance(text, dict) else text)
    return pd.Rig.load(str(path))


def test_rig_built_in_code_equals_the_file():
    # tentacle_swirl.json, probe by probe, with the probes' keys set one at a time.
    rig = pd.Rig.from_dict({"blend": "lie", "weights": {"mode": "inverse", "power": 2},
                            "probes": [{"name": "base", "rest": {"position": [0, 0, 0]}}]})
    tip = rig.probes.append(pd.Probe(name="tip", rest={"position": [0.4, 0, 3]}))
    assert tip.in_rig and tip.pose == {} and tip.keys == []
    tip.set_key(48, {"rotate": {"axis": [0, 1, 0], "degrees": 720}})
    tip.set_key(1, {"rotate": {"axis": [0, 1, 0], "degrees": 0}})
    assert [frame for frame, _ in tip.keys] == [1.0, 48.0] and tip.pose is None
    assert rig.probes.names() == ["base", "tip"] and rig.frames == (1.0, 48.0)
    np.testing.assert_array_equal(rig.probes["tip"].rest[:3, 3], [0.4, 0, 3])
    loaded = pd.Rig.load(str(TENTACLE_RIG))
    for frame in (1.0, 12.5, 30.0, 48.0):
        np.testing.assert_array_equal(deformed(rig, frame), deformed(loaded, frame))


def test_edits_equal_the_edited_file(tmp_path):
    text = json.loads(TENTACLE_RIG.read_text())
    rig = pd.Rig.load(str(TENTACLE_RIG))
    before = deformed(rig)
    tip = rig.probes[-1]
    tip.radius = 0.5
    tip.strength = 2.0
    rig.probes[0].rest = np.array([[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    tip.set_key(24, {"rotate": {"axis": [0, 1, 0], "degrees": 200}, "translate": [0, 0.5, 0]})
    text["probes"][1].update(radius=0.5, strength=2.0)
    text["probes"][0]["rest"] = {"position": [0.1, 0, 0]}
    text["probes"][1]["keys"].insert(1, {"frame": 24, "pose": {"rotate": {"axis": [0, 1, 0], "degrees": 200},
                                                               "translate": [0, 0.5, 0]}})
    edited_file = file_rig(tmp_path, text)
    assert not np.array_equal(deformed(rig), before)
    for frame in (10.0, 24.0, 36.0):
        np.testing.assert_array_equal(deformed(rig, frame), deformed(edited_file, frame))
    # A key removed and a still pose set: the file with the same pose.
    tip.remove_key(24)
    tip.pose = {"translate": [0, 0, 1]}
    del text["probes"][1]["keys"]
    text["probes"][1]["pose"] = {"translate": [0, 0, 1]}
    np.testing.assert_array_equal(deformed(rig), deformed(file_rig(tmp_path, text, "still.json")))
    # A probe removed: the file without it.
    rig.probes.remove("base")
    del text["probes"][0]
    assert len(rig) == 1 and "base" not in rig.probes
    np.testing.assert_array_equal(deformed(rig), deformed(file_rig(tmp_path, text, "one.json")))


def test_bad_edits_raise_the_parsers_message_and_change_nothing():
    rig = pd.Rig.load(str(TENTACLE_RIG))
    before = rig.to_dict()
    name = str(TENTACLE_RIG)
    with pytest.raises(pd.InputError, match=rf"^{name}: probes\[1\]\.radius: expected a number in \[1e-15, 1e15\], "
                                            r"got -1$"):
        rig.probes["tip"].radius = -1
    with pytest.raises(pd.InputError, match=r"probes\[1\]\.name: duplicate name \"base\" \(also probes\[0\]\)$"):
        rig.probes["tip"].name = "base"
    with pytest.raises(pd.InputError, match=r"probes\[0\]\.rest\.matrix: mirrored frame \(det < 0\)$"):
        rig.probes[0].rest = np.diag([-1.0, 1, 1, 1])
    with pytest.raises(pd.InputError, match=r"^pose: expected a \(4, 4\) matrix or a dict as rig\.md has it$"):
        rig.probes[0].pose = np.eye(3)
    with pytest.raises(pd.InputError, match=r"^probe 'tip': no key at frame 5\.0$"):
        rig.probes["tip"].remove_key(5)
    with pytest.raises(pd.InputError, match=r"^probe: probes\[0\]\.strength: expected a number in \[0, 1e15\]"):
        pd.Probe(name="alone", strength=-2)
    with pytest.raises(pd.InputError, match=r"^rig: a number is NaN or infinite"):
        pd.Rig.from_dict({"probes": [{"radius": float("nan")}]})
    assert rig.to_dict() == before
    rig.probes.remove(0)
    with pytest.raises(pd.InputError, match=rf"^{name}: probes: expected at least one probe$"):
        rig.probes.remove("tip")
    with pytest.raises(KeyError):
        rig.probes["nobody"]


def test_a_probe_alone_and_a_deformer_keep_their_copies():
    probe = pd.Probe(name="p", radius=2.0, pose=np.diag([2.0, 1, 1, 1]))
    assert not probe.in_rig and probe.constraint_radius == 1.0  # radius / 2
    probe.radius = 4.0
    assert probe.constraint_radius == 2.0
    assert probe.pose == {"matrix": list(np.diag([2.0, 1, 1, 1]).ravel())}
    rig = pd.Rig.from_dict({"probes": [probe.to_dict()]})
    deformer = pd.Deformer(rig, backend="cpu")
    before = deformer.deform(POINTS)
    rig.probes["p"].pose = {"translate": [1, 0, 0]}
    np.testing.assert_array_equal(deformer.deform(POINTS), before)  # made before the edit
    np.testing.assert_allclose(deformed(rig), POINTS + [1, 0, 0], atol=1e-12)
    assert probe.pose != rig.probes["p"].pose  # the rig holds a copy


@pytest.mark.parametrize("rig_name", sorted(p.name for p in RIGS.glob("*.json")))
def test_to_dict_round_trips_every_bundled_rig(tmp_path, rig_name):
    loaded = pd.Rig.load(str(RIGS / rig_name))
    written = loaded.to_dict()
    again = pd.Rig.from_dict(written)
    assert again.to_dict() == written
    if "harmonic" not in json.dumps(written):
        frame = np.mean(loaded.frames) if loaded.frames else 1.0
        np.testing.assert_array_equal(deformed(again, frame), deformed(loaded, frame))


def test_saved_rig_deforms_as_the_file_on_the_command_line(tmp_path):
    rig = pd.Rig.load(str(TENTACLE_RIG))
    rig.probes["tip"].strength = 3.0
    rig.save(str(tmp_path / "saved.json"))
    text = json.loads(TENTACLE_RIG.read_text())
    text["probes"][1]["strength"] = 3.0
    (tmp_path / "by_hand.json").write_text(json.dumps(text))
    cli_deform(tmp_path / "saved.json", ASSETS / "tentacle.ply", tmp_path / "a.ply", 30, "cpu")
    cli_deform(tmp_path / "by_hand.json", ASSETS / "tentacle.ply", tmp_path / "b.ply", 30, "cpu")
    assert (tmp_path / "a.ply").read_bytes() == (tmp_path / "b.ply").read_bytes()
    points = pd.load(str(ASSETS / "tentacle.ply"))
    points["positions"] = pd.deform(rig, points["positions"], 30.0, backend="cpu")
    pd.save(str(tmp_path / "python.ply"), points)
    assert (tmp_path / "python.ply").read_bytes() == (tmp_path / "a.ply").read_bytes()
