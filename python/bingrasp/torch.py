"""PyTorch access to a bingrasp dataset: one sample per view, the paper's three targets.

    from torch.utils.data import DataLoader
    from bingrasp.torch import GraspDataset, collate
    ds = GraspDataset("out/demo", split="train")
    loader = DataLoader(ds, batch_size=4, num_workers=2, collate_fn=collate)
    loss = torch.nn.functional.cross_entropy(logits, batch["suction"], ignore_index=255)

A sample is a dict of tensors:
    rgb            (3, H, W) float32 in [0, 1]
    depth          (1, H, W) float32 metres (0 = invalid: no sensor return)
    suction        (H, W) int64 class index in CLASS_NAMES order (success 0, failure 1,
                   background 2) or IGNORE_INDEX (255) where the label is unknown
    finger         (H, W) int64, same classes
    angles         (12, H, W) float32 multi-hot: channel k = angle bin k succeeds
                   (bin centres bingrasp.ANGLE_BIN_CENTRES_DEG)
    suction_valid, finger_valid  (H, W) bool: target != IGNORE_INDEX
    depth_valid    (H, W) bool: depth > 0
    scene, view    int64 scene index and view index
The paper's networks predict 3 channels (success, failure, background) per gripper mode;
file values (0 background, 1 success, 2 failure, 255 ignore) are remapped to that order.

File handles: the dataset object holds only paths. Each DataLoader worker opens the HDF5 files
it reads lazily, on its first sample, and keeps them open (bingrasp's per-process handle cache
notices the fork); nothing is opened in the parent after indexing. So `num_workers > 0` is
safe with h5py, and `collate` is a plain module-level function (picklable).
"""

import numpy as np
import torch
from torch.utils.data import Dataset

from . import _reader
from ._reader import BACKGROUND, FAILURE, IGNORE, SUCCESS, angle_channels, open_dataset

CLASS_NAMES = ("success", "failure", "background")
IGNORE_INDEX = 255

# file value -> class index in CLASS_NAMES order (255 stays ignore; unknown values -> ignore)
_REMAP = np.full(256, IGNORE_INDEX, dtype=np.int64)
_REMAP[SUCCESS] = 0
_REMAP[FAILURE] = 1
_REMAP[BACKGROUND] = 2
_REMAP[IGNORE] = IGNORE_INDEX


def to_class_index(label_map):
    """Maps a uint8 label map (file values) to int64 class indices in CLASS_NAMES order."""
    return _REMAP[np.asarray(label_map, dtype=np.uint8)]


class GraspDataset(Dataset):
    """One sample per view of the scenes of `split` (see the module docstring).

    root: dataset folder. split: a split name from dataset.json (`bingrasp-dataset split`) or
    "all". labels: "default" (in the scene files) or a sidecar label set's name or folder.
    transforms: optional callable(sample dict) -> sample dict, applied last.
    ignore_invalid_depth: also mark pixels with depth == 0 as IGNORE_INDEX in suction and
    finger (and clear their angles), whatever the annotate `invalid_depth` policy was: a
    network fed the sensor's depth cannot see there.
    """

    def __init__(self, root, split="train", labels="default", transforms=None,
                 ignore_invalid_depth=False):
        ds = open_dataset(root, labels=labels)
        scenes = ds.split(split)
        if not scenes:
            raise ValueError("%s: split '%s' holds no scenes" % (root, split))
        self.root = ds.root
        self.split = split
        self.transforms = transforms
        self.ignore_invalid_depth = ignore_invalid_depth
        self.items = [(s, i) for s in scenes for i in range(s.num_views)]
        # Indexing opened the files in this process; close them so workers start clean.
        _reader._handles.close_all()

    def __len__(self):
        return len(self.items)

    def __getitem__(self, i):
        scene, v = self.items[i]
        view = _reader.View(scene, v)
        labels = view.labels
        rgb = view.rgb
        depth = view.depth.astype(np.float32)
        suction = to_class_index(labels["suction"])
        finger = to_class_index(labels["finger"])
        angles = angle_channels(labels["finger_angles"])
        if self.ignore_invalid_depth:
            hole = depth <= 0
            suction[hole] = IGNORE_INDEX
            finger[hole] = IGNORE_INDEX
            angles[:, hole] = False
        sample = {
            "rgb": torch.from_numpy(np.ascontiguousarray(rgb.transpose(2, 0, 1))).float() / 255.0,
            "depth": torch.from_numpy(depth[None]),
            "suction": torch.from_numpy(suction),
            "finger": torch.from_numpy(finger),
            "angles": torch.from_numpy(angles.astype(np.float32)),
            "suction_valid": torch.from_numpy(suction != IGNORE_INDEX),
            "finger_valid": torch.from_numpy(finger != IGNORE_INDEX),
            "depth_valid": torch.from_numpy(depth > 0),
            "scene": torch.tensor(scene.index, dtype=torch.int64),
            "view": torch.tensor(v, dtype=torch.int64),
        }
        if self.transforms is not None:
            sample = self.transforms(sample)
        return sample


def collate(samples):
    """Stacks a list of sample dicts key by key (tensors stacked, anything else listed)."""
    out = {}
    for key in samples[0]:
        values = [s[key] for s in samples]
        if isinstance(values[0], torch.Tensor):
            out[key] = torch.stack(values)
        else:
            out[key] = values
    return out
