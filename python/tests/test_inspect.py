"""bingrasp-inspect --preview and --diff on a generated mini dataset and sidecar label sets."""

import json
import os
import shutil
import subprocess

import h5py
import numpy as np
from PIL import Image

from conftest import run, tool


def make_sidecars(ds, name, change):
    """A sidecar label set (DESIGN.md layout) holding every view's labels, changed by `change`."""
    side = os.path.join(ds, "labels", name)
    os.makedirs(side)
    for f in sorted(os.listdir(os.path.join(ds, "scenes"))):
        with h5py.File(os.path.join(ds, "scenes", f), "r") as src, \
                h5py.File(os.path.join(side, f.replace(".h5", ".labels.h5")), "w") as dst:
            for v in src["views"]:
                for group in ("labels", "scores"):
                    for k in src["views/%s/%s" % (v, group)]:
                        data = src["views/%s/%s/%s" % (v, group, k)][()]
                        dst["views/%s/%s/%s" % (v, group, k)] = change(group + "/" + k, data)
    return side


def inspect(*args):
    return subprocess.run([tool("bingrasp-inspect"), *args], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)


def test_preview_writes_every_panel_sheet_and_index(mini_dataset, tmp_path):
    out = str(tmp_path / "prev")
    run([tool("bingrasp-inspect"), mini_dataset, "--preview", out])
    for s in (0, 1):
        for v in (0, 1):
            for panel in ("rgb", "depth", "instance", "material", "suction", "finger", "region"):
                img = np.array(Image.open(os.path.join(out, "scene_%06d" % s,
                                                       "view_%03d_%s.png" % (v, panel))))
                assert img.shape[1] == 160 and img.shape[2] == 3
                # the depth panel carries a scale bar below the 120-row image
                assert img.shape[0] == (120 if panel != "depth" else img.shape[0])
                if panel == "depth":
                    assert img.shape[0] > 120
        sheet = np.array(Image.open(os.path.join(out, "scene_%06d_sheet.png" % s)))
        assert sheet.shape[1] >= 7 * 320
    html = open(os.path.join(out, "index.html")).read()
    assert "scene_000000_sheet.png" in html and "suction/success" in html and "<table>" in html
    # the rgb panel is the file's rgb, unchanged
    with h5py.File(os.path.join(mini_dataset, "scenes", "scene_000001.h5"), "r") as f:
        rgb = f["views/001/rgb"][()]
    assert np.array_equal(np.array(Image.open(os.path.join(out, "scene_000001", "view_001_rgb.png"))), rgb)


def test_preview_and_diff_with_a_sidecar_label_set(mini_dataset, tmp_path):
    ds = str(tmp_path / "ds")
    shutil.copytree(mini_dataset, ds)

    def flip(name, data):  # suction success <-> failure; seal scores shifted by 0.25
        if name == "labels/suction":
            return np.where(data == 1, 2, np.where(data == 2, 1, data)).astype(np.uint8)
        if name == "scores/suction_seal":
            return (data.astype(np.float32) + 0.25).astype(np.float16)
        return data

    side = make_sidecars(ds, "flipped", flip)
    same = make_sidecars(ds, "same", lambda n, d: d)
    out = str(tmp_path / "prev")
    run([tool("bingrasp-inspect"), ds, "--preview", out, "--labels", side])
    a = np.array(Image.open(os.path.join(out, "scene_000000", "view_000_suction.png")))
    prev_default = str(tmp_path / "prev0")
    run([tool("bingrasp-inspect"), ds, "--preview", prev_default])
    b = np.array(Image.open(os.path.join(prev_default, "scene_000000", "view_000_suction.png")))
    assert not np.array_equal(a, b)  # the sidecar's labels were drawn

    p = inspect("--diff", ds, same)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "equal: 4 view(s) compared, 0 differ" in p.stdout

    diff_dir = str(tmp_path / "diffpng")
    p = inspect("--diff", ds, side, "--json", "--diff-out", diff_dir)
    assert p.returncode == 1, p.stderr
    report = json.loads(p.stdout)
    assert not report["equal"] and report["views_differing"] == 4
    for view in report["views"]:
        with h5py.File(os.path.join(ds, "scenes", "scene_%06d.h5" % view["scene"]), "r") as f:
            suction = f["views/%03d/labels/suction" % view["view"]][()]
        maps = {m["name"]: m for m in view["maps"]}
        s = maps["labels/suction"]
        assert s["changed_px"] == int((suction == 1).sum() + (suction == 2).sum())
        assert s["transitions"].get("success->failure", 0) == int((suction == 1).sum())
        assert s["transitions"].get("failure->success", 0) == int((suction == 2).sum())
        assert maps["labels/finger"]["changed_px"] == 0
        assert abs(maps["scores/suction_seal"]["max_abs_diff"] - 0.25) < 0.01
        assert os.path.isfile(os.path.join(diff_dir, "diff_scene_%06d_view_%03d.png"
                                           % (view["scene"], view["view"])))
    # within tolerance: labels still differ -> 1; only the scores -> 0 with --tolerance
    only_scores = make_sidecars(ds, "scores_only", lambda n, d: flip(n, d) if n.startswith("scores") else d)
    assert inspect("--diff", ds, only_scores).returncode == 1
    assert inspect("--diff", ds, only_scores, "--tolerance", "0.3").returncode == 0


def test_diff_of_two_label_images(tmp_path):
    a = np.zeros((10, 12), np.uint8)
    a[2:5, 3:7] = 1
    b = a.copy()
    b[2, 3] = 2
    Image.fromarray(a).save(tmp_path / "a.png")
    Image.fromarray(b).save(tmp_path / "b.png")
    p = inspect("--diff", str(tmp_path / "a.png"), str(tmp_path / "b.png"))
    assert p.returncode == 1 and "1 px changed (success->failure 1)" in p.stdout
    assert inspect("--diff", str(tmp_path / "a.png"), str(tmp_path / "a.png")).returncode == 0
    p = inspect("--diff", str(tmp_path / "a.png"), str(tmp_path / "missing.png"))
    assert p.returncode == 2 and "missing.png" in p.stderr
