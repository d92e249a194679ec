"""Read bingrasp datasets (HDF5 scene files, dataset.json, sidecar label sets) with h5py + numpy.

    import bingrasp
    ds = bingrasp.open_dataset("out/demo")            # labels="default": the scene files' own
    view = ds.views[0]
    view.rgb, view.depth, view.labels["suction"]        # numpy arrays, read when asked
    bingrasp.angle_channels(view.labels["finger_angles"])   # (12, H, W) bool

The layout is documented in the repository README ("Dataset layout") and DESIGN.md.
`bingrasp.torch.GraspDataset` wraps this for PyTorch (imported separately so that this
module needs only h5py and numpy).
"""

from ._reader import (
    ANGLE_BIN_CENTRES_DEG,
    BACKGROUND,
    FAILURE,
    FORMAT_VERSION,
    IGNORE,
    MATERIAL_NAMES,
    NUM_ANGLE_BINS,
    SUCCESS,
    BingraspFormatError,
    Dataset,
    LabelSet,
    ObjectInfo,
    Scene,
    View,
    angle_channels,
    open_dataset,
    open_scene,
)

__version__ = "0.1.0"

__all__ = [
    "ANGLE_BIN_CENTRES_DEG",
    "BACKGROUND",
    "FAILURE",
    "FORMAT_VERSION",
    "IGNORE",
    "MATERIAL_NAMES",
    "NUM_ANGLE_BINS",
    "SUCCESS",
    "BingraspFormatError",
    "Dataset",
    "LabelSet",
    "ObjectInfo",
    "Scene",
    "View",
    "angle_channels",
    "open_dataset",
    "open_scene",
]
