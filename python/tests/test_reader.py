"""bingrasp (h5py + numpy reader) against the bytes of files made by bingrasp-gen."""

import json
import os
import shutil

import h5py
import numpy as np
import pytest

import bingrasp


def test_views_match_the_hdf5_datasets(mini_dataset):
    ds = bingrasp.open_dataset(mini_dataset)
    assert len(ds.scenes) == 2
    assert len(ds.views) == 4
    for view in ds.views:
        with h5py.File(view.scene.path, "r") as f:
            g = f["views/%03d" % view.index]
            for name in ("rgb", "depth", "depth_gt", "instance", "normals", "material", "K",
                         "world_from_cam"):
                got = getattr(view, name)
                want = g[name][()]
                assert got.dtype == want.dtype, name
                assert got.tobytes() == want.tobytes(), name
            assert view.rgb.shape == (120, 160, 3)
            assert sorted(view.labels) == sorted(g["labels"].keys())
            for name in g["labels"]:
                assert view.labels[name].tobytes() == g["labels"][name][()].tobytes()
            for name in g["scores"]:
                assert view.scores[name].dtype == np.float16
                assert view.scores[name].tobytes() == g["scores"][name][()].tobytes()
    # the maps the paper's networks need are there
    assert {"suction", "finger", "finger_angles", "region"} <= set(ds.views[0].labels)


def test_objects_and_scene_metadata(mini_dataset):
    scene = bingrasp.open_dataset(mini_dataset).scenes[1]
    assert scene.index == 1
    objs = scene.objects
    assert [o.instance_id for o in objs] == list(range(1, len(objs) + 1))
    with h5py.File(scene.path, "r") as f:
        assert [o.name for o in objs] == [n.decode() for n in f["objects/name"][()]]
        assert np.array_equal(np.stack([o.world_from_object for o in objs]),
                              f["objects/world_from_object"][()])
        assert scene.attrs["seed"] == f.attrs["seed"]
    assert all(o.material_name in ("other", "metallic", "transparent") for o in objs)
    # instance ids in the images refer to rows of /objects
    inst = scene.views[0].instance
    assert inst.max() <= len(objs)


def test_angle_channels_unpack_each_bit():
    mask = np.array([[0, 1], [0b100000000001, 0xFFF]], dtype=np.uint16)
    ch = bingrasp.angle_channels(mask)
    assert ch.shape == (12, 2, 2) and ch.dtype == bool
    assert not ch[:, 0, 0].any()
    assert ch[:, 0, 1].tolist() == [True] + [False] * 11
    assert ch[:, 1, 0].tolist() == [True] + [False] * 10 + [True]
    assert ch[:, 1, 1].all()
    assert bingrasp.ANGLE_BIN_CENTRES_DEG[0] == -90 and bingrasp.ANGLE_BIN_CENTRES_DEG[11] == 75


def _copy_dataset(src, dst):
    shutil.copytree(src, dst)
    return dst


def test_sidecar_label_set_selected_by_name(mini_dataset, tmp_path):
    root = _copy_dataset(mini_dataset, str(tmp_path / "ds"))
    side_dir = os.path.join(root, "labels", "other_gripper")
    os.makedirs(side_dir)
    ds = bingrasp.open_dataset(root)
    # A sidecar per DESIGN.md: /views/NNN/labels/... and /views/NNN/scores/... only.
    for scene in ds.scenes:
        with h5py.File(scene.path, "r") as src, \
                h5py.File(os.path.join(side_dir, "scene_%06d.labels.h5" % scene.index), "w") as dst:
            dst.attrs["format_version"] = 1
            for v in src["views"]:
                suction = src["views/%s/labels/suction" % v][()]
                flipped = np.where(suction == 1, 2, np.where(suction == 2, 1, suction))
                dst["views/%s/labels/suction" % v] = flipped.astype(np.uint8)
                dst["views/%s/labels/finger" % v] = src["views/%s/labels/finger" % v][()]
                dst["views/%s/scores/suction_seal" % v] = np.zeros((120, 160), np.float16)
    assert "other_gripper" in ds.label_sets()
    alt = bingrasp.open_dataset(root, labels="other_gripper")
    by_path = bingrasp.open_dataset(root, labels=side_dir)
    for a, b, d in zip(alt.views, by_path.views, ds.views):
        s_default, s_alt = d.labels["suction"], a.labels["suction"]
        assert np.array_equal(s_alt == 1, s_default == 2)
        assert np.array_equal(s_alt == 2, s_default == 1)
        assert np.array_equal(b.labels["suction"], s_alt)
        assert sorted(a.labels) == ["finger", "suction"]
        assert not a.scores["suction_seal"].any()
        assert np.array_equal(a.rgb, d.rgb)  # images still come from the scene file
    with pytest.raises(bingrasp.BingraspFormatError, match="no label set 'nope'"):
        bingrasp.open_dataset(root, labels="nope")


def test_splits_from_dataset_json(mini_dataset, tmp_path):
    root = _copy_dataset(mini_dataset, str(tmp_path / "ds"))
    path = os.path.join(root, "dataset.json")
    with open(path) as fh:
        manifest = json.load(fh)
    manifest["splits"] = {"train": [0], "val": ["scenes/scene_000001.h5"], "test": []}
    with open(path, "w") as fh:
        json.dump(manifest, fh)
    ds = bingrasp.open_dataset(root)
    assert [s.index for s in ds.split("train")] == [0]
    assert [s.index for s in ds.split("val")] == [1]
    assert ds.split("test") == []
    assert len(ds.split("all")) == 2
    with pytest.raises(bingrasp.BingraspFormatError, match="no split 'holdout'"):
        ds.split("holdout")
    manifest["splits"] = {"train": [7]}
    with open(path, "w") as fh:
        json.dump(manifest, fh)
    with pytest.raises(bingrasp.BingraspFormatError, match="splits.train names scene 7"):
        bingrasp.open_dataset(root)


def test_bad_inputs_name_the_file(tmp_path):
    with pytest.raises(bingrasp.BingraspFormatError, match="no such dataset folder"):
        bingrasp.open_dataset(str(tmp_path / "missing"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(bingrasp.BingraspFormatError, match="holds no scene files"):
        bingrasp.open_dataset(str(tmp_path / "empty"))
    bad = tmp_path / "scene_000000.h5"
    bad.write_bytes(b"not hdf5 at all")
    with pytest.raises(bingrasp.BingraspFormatError, match="scene_000000.h5: not a readable HDF5"):
        bingrasp.open_scene(str(bad))
    with h5py.File(str(tmp_path / "v9.h5"), "w") as f:
        f.attrs["format_version"] = 9
        f.create_group("views")
    with pytest.raises(bingrasp.BingraspFormatError, match="format_version 9"):
        bingrasp.open_scene(str(tmp_path / "v9.h5"))


def _rewrite(path, name, value):
    with h5py.File(path, "a") as f:
        del f[name]
        f[name] = value


@pytest.mark.parametrize("case, message", [
    ("depth_shape", r"views/000/depth is float32 3x3, expected float32 120x160"),
    ("suction_dtype", r"views/000/labels/suction is float64 120x160, expected uint8 120x160"),
    ("suction_value", r"views/000/labels/suction pixel \(u 4, v 2\) has value 7; label classes"),
    ("score_shape", r"views/000/scores/suction_seal is float16 120x1, expected float16 or float32"),
    ("no_views", r"scene_000000.h5: has no 'views' group"),
    ("json_list", r"dataset.json: expected a JSON object, got a list"),
])
def test_malformed_files_name_the_array_and_what_was_expected(mini_dataset, tmp_path, case,
                                                               message):
    root = _copy_dataset(mini_dataset, str(tmp_path / "ds"))
    scene = os.path.join(root, "scenes", "scene_000000.h5")
    if case == "depth_shape":
        _rewrite(scene, "views/000/depth", np.zeros((3, 3), np.float32))
    elif case == "suction_dtype":
        _rewrite(scene, "views/000/labels/suction", np.zeros((120, 160), np.float64))
    elif case == "suction_value":
        labels = np.zeros((120, 160), np.uint8)
        labels[2, 4] = 7
        _rewrite(scene, "views/000/labels/suction", labels)
    elif case == "score_shape":
        _rewrite(scene, "views/000/scores/suction_seal", np.zeros((120, 1), np.float16))
    elif case == "no_views":
        with h5py.File(scene, "a") as f:
            del f["views"]
    elif case == "json_list":
        with open(os.path.join(root, "dataset.json"), "w") as fh:
            fh.write("[1, 2]")
    with pytest.raises(bingrasp.BingraspFormatError, match=message):
        view = bingrasp.open_dataset(root).views[0]
        view.depth, view.labels["suction"], view.scores["suction_seal"]


def test_pip_installs_the_package_offline(tmp_path):
    """`pip install ./python` into a venv that sees Debian's h5py/numpy, with no index."""
    import subprocess
    import sys

    from conftest import REPO

    src = tmp_path / "src"
    shutil.copytree(os.path.join(REPO, "python"), src, ignore=shutil.ignore_patterns("tests"))
    venv = tmp_path / "venv"
    # No pip inside the venv (bootstrapping it is slow): the interpreter's pip installs into it.
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip",
                    str(venv)], check=True)
    p = subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"),
                        "install", "--no-index", "-q", str(src)],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert p.returncode == 0, p.stdout
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    p = subprocess.run([str(venv / "bin" / "python"), "-c",
                        "import bingrasp, bingrasp.torch; print(bingrasp.__file__)"],
                       cwd=str(tmp_path), env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True)
    assert p.returncode == 0, p.stderr
    assert str(venv) in p.stdout
