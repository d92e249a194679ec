"""bingrasp.torch.GraspDataset through a 2-worker DataLoader, checked against the HDF5 bytes."""

import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from bingrasp import _reader
from bingrasp.torch import CLASS_NAMES, IGNORE_INDEX, GraspDataset, collate

from conftest import REPO


def _raw(ds_root, scene, view):
    with h5py.File(os.path.join(ds_root, "scenes/scene_%06d.h5" % scene), "r") as f:
        g = f["views/%03d" % view]
        return {k: g[k][()] for k in ("rgb", "depth")} | {
            k: g["labels/" + k][()] for k in ("suction", "finger", "finger_angles")}


def _expected_class(file_map):
    out = np.full(file_map.shape, IGNORE_INDEX, np.int64)
    out[file_map == 1] = CLASS_NAMES.index("success")
    out[file_map == 2] = CLASS_NAMES.index("failure")
    out[file_map == 0] = CLASS_NAMES.index("background")
    return out


def _add_pid(sample):
    sample["pid"] = torch.tensor(os.getpid())
    return sample


def test_two_worker_loader_matches_the_files(mini_dataset):
    ds = GraspDataset(mini_dataset, split="all", transforms=_add_pid)
    assert len(ds) == 4
    assert not _reader._handles.files  # nothing left open in the parent for workers to inherit
    loader = DataLoader(ds, batch_size=1, num_workers=2, collate_fn=collate, shuffle=False)
    seen, pids = set(), set()
    for batch in loader:
        assert batch["rgb"].shape == (1, 3, 120, 160) and batch["rgb"].dtype == torch.float32
        assert batch["depth"].shape == (1, 1, 120, 160)
        assert batch["suction"].dtype == torch.int64 and batch["suction"].shape == (1, 120, 160)
        assert batch["angles"].shape == (1, 12, 120, 160)
        s, v = int(batch["scene"][0]), int(batch["view"][0])
        seen.add((s, v))
        pids.add(int(batch["pid"][0]))
        raw = _raw(mini_dataset, s, v)
        rgb = (batch["rgb"][0].numpy().transpose(1, 2, 0) * 255).round().astype(np.uint8)
        assert np.array_equal(rgb, raw["rgb"])
        assert batch["depth"][0, 0].numpy().tobytes() == raw["depth"].tobytes()
        for name in ("suction", "finger"):
            assert np.array_equal(batch[name][0].numpy(), _expected_class(raw[name]))
            assert np.array_equal(batch[name + "_valid"][0].numpy(), raw[name] != 255)
        for k in range(12):
            bit = (raw["finger_angles"] >> k) & 1
            assert np.array_equal(batch["angles"][0, k].numpy(), bit.astype(np.float32))
        assert np.array_equal(batch["depth_valid"][0].numpy(), raw["depth"] > 0)
    assert seen == {(0, 0), (0, 1), (1, 0), (1, 1)}
    assert len(pids) == 2 and os.getpid() not in pids  # each worker read with its own handles
    # the labels carry all three classes somewhere (the test would be weak otherwise)
    all_suction = np.concatenate([_raw(mini_dataset, s, v)["suction"].ravel() for s, v in seen])
    assert {0, 1, 2} <= set(np.unique(all_suction).tolist())


def test_batches_stack_and_cross_entropy_accepts_the_targets(mini_dataset):
    ds = GraspDataset(mini_dataset, split="all")
    batch = next(iter(DataLoader(ds, batch_size=4, num_workers=2, collate_fn=collate)))
    assert batch["suction"].shape == (4, 120, 160)
    logits = torch.zeros(4, 3, 120, 160, requires_grad=True)
    loss = torch.nn.functional.cross_entropy(logits, batch["suction"], ignore_index=IGNORE_INDEX)
    assert abs(loss.item() - np.log(3)) < 1e-5


def test_ignore_invalid_depth_marks_holes_ignore(mini_dataset):
    plain = GraspDataset(mini_dataset, split="all")
    strict = GraspDataset(mini_dataset, split="all", ignore_invalid_depth=True)
    holes_total = 0
    for i in range(len(plain)):
        a, b = plain[i], strict[i]
        hole = a["depth"][0] <= 0
        holes_total += int(hole.sum())
        assert (b["suction"][hole] == IGNORE_INDEX).all()
        assert (b["finger"][hole] == IGNORE_INDEX).all()
        assert not b["angles"][:, hole].any()
        assert torch.equal(b["suction"][~hole], a["suction"][~hole])
    assert holes_total > 0  # the L515 profile drops pixels; otherwise this tested nothing


def test_split_selection_and_missing_split(mini_dataset, tmp_path):
    root = str(tmp_path / "ds")
    shutil.copytree(mini_dataset, root)
    with pytest.raises(ValueError, match="no split 'train'"):
        GraspDataset(root)  # no splits written yet: say so, do not silently use everything
    path = os.path.join(root, "dataset.json")
    with open(path) as fh:
        m = json.load(fh)
    m["splits"] = {"train": [1], "val": [0]}
    with open(path, "w") as fh:
        json.dump(m, fh)
    train = GraspDataset(root)
    assert len(train) == 2 and {int(train[i]["scene"]) for i in range(2)} == {1}


def test_train_tiny_example_loss_decreases(mini_dataset):
    p = subprocess.run([sys.executable, os.path.join(REPO, "examples", "train_tiny.py"),
                        mini_dataset, "--steps", "8", "--split", "all"],
                       cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       env=dict(os.environ, PYTHONPATH=os.path.join(REPO, "python")))
    assert p.returncode == 0, p.stderr
    losses = [float(line.split()[-1]) for line in p.stdout.splitlines() if line.startswith("step")]
    assert len(losses) == 8
    assert losses[-1] < losses[0]
