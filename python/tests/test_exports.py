"""bingrasp-export's outputs, re-read by readers written here from each format's specification
(not from bingrasp's code) and compared with the HDF5 scene files they came from."""

import csv
import json
import math
import os
import struct

import h5py
import numpy as np
import pytest
import yaml
from PIL import Image

from conftest import REPO, run, tool


def export(fmt, src, out, *extra):
    return run([tool("bingrasp-export"), "--format", fmt, src, out, *extra])


def scenes(ds):
    with open(os.path.join(ds, "dataset.json")) as fh:
        files = json.load(fh)["scene_files"]
    return [(int(os.path.basename(f)[6:12]), os.path.join(ds, f)) for f in files]


def png(path):
    return np.array(Image.open(path))


def png_bit_depth(path):
    """Bit depth from the PNG IHDR chunk (signature 8 bytes, length 4, type 4, w 4, h 4)."""
    with open(path, "rb") as fh:
        head = fh.read(26)
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return head[24], head[25]  # bit depth, colour type (0 = grey)


# ---- COCO: RLE "counts" strings per the COCO format (LEB128-like 5-bit groups, +48) ----
def coco_rle_decode(counts, h, w):
    runs, p = [], 0
    while p < len(counts):
        x, k, more = 0, 0, True
        while more:
            c = ord(counts[p]) - 48
            x |= (c & 0x1F) << (5 * k)
            more = bool(c & 0x20)
            p += 1
            k += 1
            if not more and (c & 0x10):
                x |= -1 << (5 * k)
        if len(runs) > 2:
            x += runs[-2]
        runs.append(x)
    assert sum(runs) == h * w, "runs cover %d of %d pixels" % (sum(runs), h * w)
    flat = np.zeros(h * w, np.uint8)
    pos, val = 0, 0
    for r in runs:
        flat[pos:pos + r] = val
        pos += r
        val ^= 1
    return flat.reshape(w, h).T  # column-major


def test_coco_rle_decodes_back_to_the_instance_map(mini_dataset, tmp_path):
    out = str(tmp_path / "coco")
    export("coco", mini_dataset, out)
    with open(os.path.join(out, "annotations", "instances_all.json")) as fh:
        coco = json.load(fh)
    with open(os.path.join(REPO, "samples", "objects.yaml")) as fh:
        manifest_names = [o["name"] for o in yaml.safe_load(fh)["objects"]]
    assert [c["name"] for c in coco["categories"]] == manifest_names
    assert [c["id"] for c in coco["categories"]] == list(range(1, len(manifest_names) + 1))
    assert len(coco["images"]) == 4
    anns_of = {}
    for a in coco["annotations"]:
        anns_of.setdefault(a["image_id"], []).append(a)
    assert len({a["id"] for a in coco["annotations"]}) == len(coco["annotations"])
    for im in coco["images"]:
        path = os.path.join(mini_dataset, "scenes", "scene_%06d.h5" % im["scene_index"])
        with h5py.File(path, "r") as f:
            g = f["views/%03d" % im["view"]]
            inst, rgb = g["instance"][()], g["rgb"][()]
            names = [n.decode() for n in f["objects/name"][()]]
        assert np.array_equal(png(os.path.join(out, "images", im["file_name"])), rgb)
        rebuilt = np.zeros_like(inst)
        for a in anns_of.get(im["id"], []):
            h, w = a["segmentation"]["size"]
            assert (h, w) == inst.shape == (im["height"], im["width"])
            m = coco_rle_decode(a["segmentation"]["counts"], h, w)
            assert m.sum() == a["area"] > 0
            ys, xs = np.nonzero(m)
            assert a["bbox"] == [xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1]
            assert coco["categories"][a["category_id"] - 1]["name"] == names[a["instance_id"] - 1]
            assert not (rebuilt[m == 1]).any()  # masks do not overlap
            rebuilt[m == 1] = a["instance_id"]
        assert np.array_equal(rebuilt, inst)


# ---- BOP: poses, camera, depth scale, masks, models (bop_toolkit's documented layout) ----
def read_ply_vertices(path):
    with open(path, "rb") as fh:
        lines = []
        while True:
            line = fh.readline().decode().strip()
            lines.append(line)
            if line == "end_header":
                break
        assert lines[1] == "format ascii 1.0", lines[1]
        n = int(next(l.split()[2] for l in lines if l.startswith("element vertex")))
        return np.array([[float(x) for x in fh.readline().split()[:3]] for _ in range(n)])


def test_bop_round_trips_poses_depth_and_masks(mini_dataset, tmp_path):
    out = str(tmp_path / "bop")
    export("bop", mini_dataset, out)
    with open(os.path.join(out, "models", "models_info.json")) as fh:
        info = json.load(fh)
    models = {}
    for oid, mi in info.items():
        v = read_ply_vertices(os.path.join(out, "models", "obj_%06d.ply" % int(oid)))
        models[int(oid)] = v
        assert np.allclose([mi["min_x"], mi["min_y"], mi["min_z"]], v.min(0), atol=1e-3)
        assert np.allclose([mi["size_x"], mi["size_y"], mi["size_z"]], v.max(0) - v.min(0), atol=1e-3)
        sub = v[:: max(1, len(v) // 1500)]
        d = np.sqrt(((sub[:, None] - sub[None]) ** 2).sum(-1)).max()
        assert d - 1e-3 <= mi["diameter"] <= np.sqrt(((v.max(0) - v.min(0)) ** 2).sum()) + 1e-3
    for idx, path in scenes(mini_dataset):
        d = os.path.join(out, "train_pbr", "%06d" % idx)
        gt = json.load(open(os.path.join(d, "scene_gt.json")))
        cams = json.load(open(os.path.join(d, "scene_camera.json")))
        ginfo = json.load(open(os.path.join(d, "scene_gt_info.json")))
        with h5py.File(path, "r") as f:
            names = [n.decode() for n in f["objects/name"][()]]
            world_from_obj = f["objects/world_from_object"][()]
            for key in gt:
                g = f["views/%03d" % int(key)]
                cam = cams[key]
                K = np.array(cam["cam_K"]).reshape(3, 3)
                assert np.allclose(K, g["K"][()])
                cam_from_world = np.eye(4)
                cam_from_world[:3, :3] = np.array(cam["cam_R_w2c"]).reshape(3, 3)
                cam_from_world[:3, 3] = np.array(cam["cam_t_w2c"]) / 1000.0
                assert np.allclose(np.linalg.inv(cam_from_world), g["world_from_cam"][()], atol=1e-9)
                depth_path = os.path.join(d, "depth", "%06d.png" % int(key))
                assert png_bit_depth(depth_path) == (16, 0)
                depth_png = png(depth_path)
                depth_m = depth_png.astype(np.float64) * cam["depth_scale"] / 1000.0
                assert np.abs(depth_m - g["depth"][()]).max() <= 0.5 * cam["depth_scale"] / 1000 + 1e-7
                inst = g["instance"][()]
                for k, (pose, gi) in enumerate(zip(gt[key], ginfo[key])):
                    cam_from_obj = np.eye(4)
                    cam_from_obj[:3, :3] = np.array(pose["cam_R_m2c"]).reshape(3, 3)
                    cam_from_obj[:3, 3] = np.array(pose["cam_t_m2c"]) / 1000.0
                    # the round trip: BOP pose and camera give back bingrasp's world_from_object
                    assert np.allclose(np.linalg.inv(cam_from_world) @ cam_from_obj,
                                       world_from_obj[k], atol=1e-9)
                    assert info[str(pose["obj_id"])]["name"] == names[k]
                    stem = "%06d_%06d.png" % (int(key), k)
                    visib = png(os.path.join(d, "mask_visib", stem)) > 0
                    full = png(os.path.join(d, "mask", stem)) > 0
                    assert np.array_equal(visib, inst == k + 1)
                    assert gi["px_count_visib"] == visib.sum()
                    assert gi["px_count_all"] == full.sum()
                    if visib.sum() > 20:
                        assert (visib & full).sum() >= 0.97 * visib.sum()  # visible part of silhouette
                        ys, xs = np.nonzero(visib)
                        assert gi["bbox_visib"] == [xs.min(), ys.min(), xs.max() - xs.min() + 1,
                                                    ys.max() - ys.min() + 1]
                        assert 0 < gi["visib_fract"] <= 1
                    # bbox_obj: the model's vertices projected with cam_K and the pose
                    p = (cam_from_obj[:3, :3] @ (models[pose["obj_id"]].T / 1000.0)).T + cam_from_obj[:3, 3]
                    uv = (K @ p.T).T
                    uv = uv[:, :2] / uv[:, 2:]
                    x0, y0 = np.floor(uv.min(0) + 0.5)
                    assert abs(gi["bbox_obj"][0] - x0) <= 1 and abs(gi["bbox_obj"][1] - y0) <= 1


# ---- grasp rectangles: GraspNet .npy (NumPy format spec) and Jacquard text ----
def read_npy(path):
    with open(path, "rb") as fh:
        assert fh.read(6) == b"\x93NUMPY"
        major, minor = fh.read(2)
        (hlen,) = struct.unpack("<H", fh.read(2))
        header = eval(fh.read(hlen).decode())  # a Python dict literal, per the spec
        data = np.frombuffer(fh.read(), dtype=np.dtype(header["descr"]))
        return data.reshape(header["shape"])


def test_grasp_rectangles_graspnet_and_jacquard_agree_with_the_labels(mini_dataset, tmp_path):
    gn, jq = str(tmp_path / "gn"), str(tmp_path / "jq")
    export("graspnet-rect", mini_dataset, gn, "--nms-radius-px", "5")
    export("jacquard", mini_dataset, jq, "--nms-radius-px", "5")
    names = open(os.path.join(gn, "object_names.txt")).read().split()
    total = 0
    for idx, path in scenes(mini_dataset):
        cam = os.path.join(gn, "scenes", "scene_%04d" % idx, "bingrasp")
        K = read_npy(os.path.join(cam, "camK.npy"))
        with h5py.File(path, "r") as f:
            assert np.array_equal(K, f["views/000/K"][()])
            obj_names = [n.decode() for n in f["objects/name"][()]]
            for v in range(len(f["views"])):
                g = f["views/%03d" % v]
                inst, finger = g["instance"][()], g["labels/finger"][()]
                rects = read_npy(os.path.join(cam, "rect", "%04d.npy" % v))
                assert rects.dtype == np.float32 and rects.shape[1] == 7
                stem = "scene_%06d_view_%03d" % (idx, v)
                lines = open(os.path.join(jq, stem, stem + "_grasps.txt")).read().split()
                assert len(lines) == len(rects)
                total += len(rects)
                assert (len(rects) > 0) == (finger == 1).any()
                for r, line in zip(rects, lines):
                    cx, cy, ox, oy, height, score, oid = r
                    x, y, theta, w, h = [float(t) for t in line.split(";")]
                    assert 0 < score <= 1 and height > 0
                    angle = math.degrees(math.atan2(oy - cy, ox - cx))
                    assert abs(theta - round(theta / 15) * 15) < 1e-3 and -90 <= theta < 90
                    assert abs(((angle - theta) + 90) % 180 - 90) < 0.2  # same direction
                    assert abs(x - cx) < 0.01 and abs(y - cy) < 0.01
                    assert abs(w - 2 * math.hypot(ox - cx, oy - cy)) < 0.05
                    assert names[int(oid)] in obj_names
                    jaw_px = 0.02 * K[0, 0] / g["depth_gt"][()][inst > 0].max()
                    assert height >= jaw_px * 0.99
                # per object, kept grasps are at least the NMS radius apart
                for oid in set(rects[:, 6].tolist()):
                    c = rects[rects[:, 6] == oid][:, :2]
                    if len(c) > 1:
                        dist = np.sqrt(((c[:, None] - c[None]) ** 2).sum(-1))
                        assert dist[~np.eye(len(c), dtype=bool)].min() >= 5 - 1e-3
    assert total > 0


# ---- SMD crops: ImageFolder + CSV index ----
def test_smd_crops_are_the_rgb_around_grasp_pixels_with_the_centre_material(mini_dataset, tmp_path):
    out = str(tmp_path / "smd")
    export("smd", mini_dataset, out, "--sigma-px", "4", "--crops-per-view", "10")
    rows = list(csv.DictReader(open(os.path.join(out, "index.csv"))))
    assert rows and len(rows) <= 4 * 10
    classes = {"other": 0, "metallic": 1, "transparent": 2}
    seen = set()
    for r in rows:
        s, v, u, vv = int(r["scene"]), int(r["view"]), int(r["u"]), int(r["v"])
        with h5py.File(os.path.join(mini_dataset, "scenes", "scene_%06d.h5" % s), "r") as f:
            g = f["views/%03d" % v]
            rgb, mat = g["rgb"][()], g["material"][()]
            suc, fin = g["labels/suction"][()], g["labels/finger"][()]
        crop = png(os.path.join(out, r["file"]))
        assert crop.shape == (80, 80, 3)
        assert np.array_equal(crop, rgb[vv - 40:vv + 40, u - 40:u + 40])
        assert r["file"].startswith(r["class"] + "/")
        assert mat[vv, u] == classes[r["class"]]
        gu, gv = int(r["grasp_u"]), int(r["grasp_v"])
        assert suc[gv, gu] == 1 or fin[gv, gu] == 1
        assert math.hypot(gu - u, gv - vv) < 4 * 6  # within 6 sigma
        seen.add(r["class"])
    assert set(os.listdir(out)) >= {"other", "metallic", "transparent", "index.csv", "index.json"}
    # same seed, same crops; the balanced option evens the classes out
    again = str(tmp_path / "smd2")
    export("smd", mini_dataset, again, "--sigma-px", "4", "--crops-per-view", "10")
    assert open(os.path.join(out, "index.csv")).read() == open(os.path.join(again, "index.csv")).read()
    bal = str(tmp_path / "smd3")
    export("smd", mini_dataset, bal, "--sigma-px", "4", "--crops-per-view", "10", "--balanced")
    counts = json.load(open(os.path.join(bal, "index.json")))["counts"]
    present = [n for n in counts.values() if n > 0]
    assert len(set(present)) == 1 and present[0] == min(
        n for n in json.load(open(os.path.join(out, "index.json")))["counts"].values() if n > 0)


def test_smd_crops_from_a_real_capture_with_material_hand_labels(tmp_path):
    """bingrasp-reproject --hdf5 of the 7-Scenes sample with material classes in the LabelMe
    file feeds the SMD exporter: real crops come out like synthetic ones."""
    cap = os.path.join(REPO, "..", "shared", "data", "captures", "7scenes-chess-16")
    if not os.path.isdir(cap):
        pytest.skip("the 7-Scenes sample is missing at %s (../shared/data)" % cap)
    src = os.path.join(REPO, "samples", "labelme", "7scenes-chess-frame-000150.json")
    label = json.load(open(src))
    mats = ["material_metallic", "material_transparent", "material_other"]
    for i, shape in enumerate(label["shapes"]):
        shape["label"] += "+" + mats[i % 3]
    lpath = str(tmp_path / "frame-000150.json")
    label["imagePath"] = os.path.basename(label.get("imagePath", "frame-000150.color.png"))
    json.dump(label, open(lpath, "w"))
    h5 = str(tmp_path / "capture.h5")
    run([tool("bingrasp-reproject"), "--capture", cap, "--label", lpath, "--out",
         str(tmp_path / "rep"), "--hdf5", h5])
    with h5py.File(h5, "r") as f:
        names = sorted(f["views"])
        mat = np.stack([f["views/%s/material" % n][()] for n in names])
    assert {0, 1, 2} <= set(np.unique(mat).tolist()), np.unique(mat)
    out = str(tmp_path / "smd")
    export("smd", h5, out, "--sigma-px", "4", "--crops-per-view", "10")
    rows = list(csv.DictReader(open(os.path.join(out, "index.csv"))))
    assert rows
    classes = {"other": 0, "metallic": 1, "transparent": 2}
    with h5py.File(h5, "r") as f:
        for r in rows:
            g = f["views/%03d" % int(r["view"])]
            u, v = int(r["u"]), int(r["v"])
            assert g["material"][v, u] == classes[r["class"]]
            crop = png(os.path.join(out, r["file"]))
            assert np.array_equal(crop, g["rgb"][v - 40:v + 40, u - 40:u + 40])
    assert len({r["class"] for r in rows}) >= 2


def test_card_states_counts_and_provenance(mini_dataset, tmp_path):
    import shutil
    ds = str(tmp_path / "ds")
    shutil.copytree(mini_dataset, ds)
    export("card", ds, ds)
    text = open(os.path.join(ds, "README.md")).read()
    meta = json.load(open(os.path.join(ds, "dataset.json")))
    assert "2 scenes, 4 views" in text
    assert meta["git_sha"] in text and str(meta["seed"]) in text
    assert "| suction | success |" in text and "![preview](card_preview.png)" in text
    assert png(os.path.join(ds, "card_preview.png")).ndim == 3
    # Licences come from the manifest's licence: keys (samples/objects.yaml: CC0-1.0).
    if "was not found" not in text:
        rows = [l for l in text.splitlines() if l.startswith("| ") and "| CC0-1.0 |" in l]
        assert rows and "**not given**" not in text, text


def test_card_names_the_objects_without_licence(mini_dataset, tmp_path):
    import shutil
    ds = str(tmp_path / "ds")
    shutil.copytree(mini_dataset, ds)
    assets = str(tmp_path / "assets")
    shutil.copytree(os.path.join(REPO, "samples"), assets)
    manifest = os.path.join(assets, "objects.yaml")
    text = open(manifest).read().replace("    licence: CC0-1.0\n", "")
    open(manifest, "w").write(text)
    meta_path = os.path.join(ds, "dataset.json")
    meta = json.load(open(meta_path))
    meta["objects_manifest"] = manifest
    json.dump(meta, open(meta_path, "w"))
    export("card", ds, ds)
    card = open(os.path.join(ds, "README.md")).read()
    assert "**not given**" in card and "have no `licence:` in the manifest" in card, card
    assert "| CC0-1.0 |" not in card, card


def test_export_refuses_bad_input_with_exit_2(mini_dataset, tmp_path):
    import subprocess
    for args in (["--format", "nope", mini_dataset, str(tmp_path / "a")],
                 ["--format", "coco", str(tmp_path / "missing"), str(tmp_path / "b")],
                 ["--format", "coco", mini_dataset, mini_dataset]):
        p = subprocess.run([tool("bingrasp-export"), *args], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
        assert p.returncode == 2, (args, p.stderr)
        assert p.stderr.count("\n") == 1, p.stderr
    assert not os.path.exists(tmp_path / "a") and not os.path.exists(tmp_path / "b")
