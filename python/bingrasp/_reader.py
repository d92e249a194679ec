"""The HDF5 reader behind `bingrasp` (h5py + numpy only).

File handles: every scene (and sidecar) file is opened lazily, on first access, and kept in a
small per-process cache (at most `MAX_OPEN_FILES` files; the least recently used is closed
first). The cache remembers the process id that opened it: after a fork (a PyTorch DataLoader
worker), the child never touches the parent's handles, it opens its own. So a Dataset object
can be built in the main process and shipped to workers as is.
"""

import collections
import collections.abc
import json
import os
import re
import threading
from dataclasses import dataclass

import h5py
import numpy as np

FORMAT_VERSION = 1

# Values of every uint8 label map (DESIGN.md "Label classes").
BACKGROUND = 0
SUCCESS = 1
FAILURE = 2
IGNORE = 255

MATERIAL_NAMES = {0: "other", 1: "metallic", 2: "transparent"}

# Finger angle bin k is centred on -90 + 15 k degrees (the direction the jaws close, from +u
# towards +v); bit k of labels/finger_angles is set when bin k succeeds.
NUM_ANGLE_BINS = 12
ANGLE_BIN_CENTRES_DEG = tuple(-90.0 + 15.0 * k for k in range(NUM_ANGLE_BINS))

MAX_OPEN_FILES = 32

# What a view holds (DESIGN.md "HDF5 scene file"): name -> (dtypes, shape); "H", "W" stand for
# the view's height and width attributes. Label maps not listed are uint8 or uint16 H x W (a
# registered labeler's own), scores float16 (or float32) H x W.
_VIEW_ARRAYS = {
    "rgb": (("uint8",), ("H", "W", 3)),
    "depth": (("float32",), ("H", "W")),
    "depth_gt": (("float32",), ("H", "W")),
    "instance": (("uint16",), ("H", "W")),
    "normals": (("float16", "int8"), ("H", "W", 3)),
    "material": (("uint8",), ("H", "W")),
    "K": (("float64",), (3, 3)),
    "distortion": (("float64",), (5,)),
    "world_from_cam": (("float64",), (4, 4)),
}
_LABEL_ARRAYS = {
    "suction": (("uint8",), ("H", "W")),
    "suction_mode": (("uint8",), ("H", "W")),
    "finger": (("uint8",), ("H", "W")),
    "finger_push": (("uint8",), ("H", "W")),
    "finger_angles": (("uint16",), ("H", "W")),
    "region": (("uint8",), ("H", "W")),
}
_OTHER_LABEL = (("uint8", "uint16"), ("H", "W"))
_SCORE = (("float16", "float32"), ("H", "W"))
# The maps that hold label classes (BACKGROUND, SUCCESS, FAILURE, IGNORE).
_CLASS_MAPS = ("suction", "finger")
_IS_CLASS = np.zeros(256, dtype=bool)
_IS_CLASS[[BACKGROUND, SUCCESS, FAILURE, IGNORE]] = True

_SCENE_RE = re.compile(r"scene_(\d+)\.h5$")


class BingraspFormatError(ValueError):
    """A file or folder is not what bingrasp writes (the message names it and says why)."""


def angle_channels(mask):
    """Unpacks a labels/finger_angles bitmask (..., H, W) uint16 into (12, ..., H, W) bool.

    Channel k is True where angle bin k (centre ANGLE_BIN_CENTRES_DEG[k]) succeeds.
    """
    mask = np.asarray(mask)
    if mask.dtype.kind not in "ui":
        raise TypeError("angle_channels expects an integer bitmask, got %s" % mask.dtype)
    bits = np.arange(NUM_ANGLE_BINS, dtype=mask.dtype).reshape((-1,) + (1,) * mask.ndim)
    return ((mask[None] >> bits) & 1).astype(bool)


class _HandleCache:
    """Per-process LRU cache of open h5py files (see the module docstring)."""

    def __init__(self, capacity=MAX_OPEN_FILES):
        self.capacity = capacity
        self.pid = None
        self.files = collections.OrderedDict()
        self.lock = threading.Lock()

    def get(self, path):
        with self.lock:
            if self.pid != os.getpid():
                # Forked: the parent's handles belong to the parent. Keep them referenced
                # (closing them here would act on the parent's HDF5 state) and open anew.
                self._inherited = getattr(self, "_inherited", []) + [self.files]
                self.files = collections.OrderedDict()
                self.pid = os.getpid()
            f = self.files.get(path)
            if f is not None:
                self.files.move_to_end(path)
                return f
            f = _open_h5(path)
            self.files[path] = f
            while len(self.files) > self.capacity:
                _, old = self.files.popitem(last=False)
                old.close()
            return f

    def close_all(self):
        with self.lock:
            if self.pid == os.getpid():
                for f in self.files.values():
                    f.close()
            self.files = collections.OrderedDict()


_handles = _HandleCache()


def _open_h5(path):
    if not os.path.isfile(path):
        raise BingraspFormatError("%s: file not found" % path)
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise BingraspFormatError("%s: not a readable HDF5 file (%s)" % (path, e)) from None


def _check_version(f, path):
    if "format_version" not in f.attrs:
        raise BingraspFormatError("%s: not a bingrasp file (no format_version attribute)" % path)
    v = int(f.attrs["format_version"])
    if v != FORMAT_VERSION:
        raise BingraspFormatError(
            "%s: has format_version %d; this reader understands format_version %d"
            % (path, v, FORMAT_VERSION)
        )


def _read_checked(path, dataset, where, spec, height, width):
    """Reads an h5py dataset after checking its dtype and shape against `spec`."""
    dtypes, dims = spec
    shape = tuple(height if d == "H" else width if d == "W" else d for d in dims)
    if dataset.dtype.name not in dtypes or tuple(dataset.shape) != shape:
        raise BingraspFormatError(
            "%s: %s is %s %s, expected %s %s"
            % (path, where, dataset.dtype.name, "x".join(map(str, dataset.shape)) or "scalar",
               " or ".join(dtypes), "x".join(map(str, shape)))
        )
    return dataset[()]


def _check_classes(path, where, labels):
    bad = ~_IS_CLASS[labels]
    if bad.any():
        v, u = np.argwhere(bad)[0]
        raise BingraspFormatError(
            "%s: %s pixel (u %d, v %d) has value %d; label classes are 0 background, 1 success, "
            "2 failure, 255 ignore" % (path, where, u, v, labels[v, u])
        )


def _attr_str(value):
    if isinstance(value, bytes):
        return value.decode("utf-8")
    return str(value)


@dataclass
class ObjectInfo:
    """One row of /objects (instance_id = row + 1)."""

    instance_id: int
    name: str
    mesh_path: str
    mesh_sha256: str
    material: int  # 0 other, 1 metallic, 2 transparent
    mass_kg: float
    scale: float
    world_from_object: np.ndarray  # 4x4 float64

    @property
    def material_name(self):
        return MATERIAL_NAMES.get(self.material, "unknown")


class _GroupMaps(collections.abc.Mapping):
    """labels/ or scores/ of one view as a read-on-access mapping name -> numpy array."""

    def __init__(self, path, group, view):
        self._path = path
        self._group = group
        self._view = view

    def _g(self):
        f = _handles.get(self._path)
        return f[self._group] if self._group in f else None

    def __getitem__(self, name):
        g = self._g()
        if g is None or name not in g:
            raise KeyError("%s: no %s/%s" % (self._path, self._group, name))
        where = "%s/%s" % (self._group, name)
        if self._group.endswith("/scores"):
            spec = _SCORE
        else:
            spec = _LABEL_ARRAYS.get(name, _OTHER_LABEL)
        height, width = self._view.height, self._view.width
        value = _read_checked(self._path, g[name], where, spec, height, width)
        if name in _CLASS_MAPS and not self._group.endswith("/scores"):
            _check_classes(self._path, where, value)
        return value

    def __iter__(self):
        g = self._g()
        return iter(sorted(g.keys()) if g is not None else [])

    def __len__(self):
        g = self._g()
        return len(g) if g is not None else 0

    @property
    def attrs(self):
        """The group's attributes (gripper YAML, annotate options, ...) as str/number values."""
        g = self._g()
        if g is None:
            return {}
        return {k: (_attr_str(v) if isinstance(v, (bytes, str)) else v) for k, v in g.attrs.items()}


class View:
    """One view of a scene. Every image attribute reads from the file when accessed."""

    def __init__(self, scene, index):
        self.scene = scene
        self.index = index
        self.name = "%03d" % index
        self._group = "views/" + self.name

    def _read(self, name):
        g = _handles.get(self.scene.path)[self._group]
        if name not in g:
            raise KeyError("%s: view %s has no %s" % (self.scene.path, self.name, name))
        return _read_checked(self.scene.path, g[name], "%s/%s" % (self._group, name),
                             _VIEW_ARRAYS[name], self.height, self.width)

    def has(self, name):
        return name in _handles.get(self.scene.path)[self._group]

    rgb = property(lambda self: self._read("rgb"), doc="H x W x 3 uint8 sRGB")
    depth = property(lambda self: self._read("depth"), doc="H x W float32 metres, 0 = invalid")
    depth_gt = property(lambda self: self._read("depth_gt"), doc="H x W float32 exact z-depth")
    instance = property(lambda self: self._read("instance"), doc="H x W uint16, 0 = no object")
    normals = property(lambda self: self._read("normals"), doc="H x W x 3 float16, camera frame")
    material = property(lambda self: self._read("material"), doc="H x W uint8, 255 = none")
    K = property(lambda self: self._read("K"), doc="3 x 3 float64 intrinsics")
    distortion = property(lambda self: self._read("distortion"), doc="k1 k2 p1 p2 k3")
    world_from_cam = property(lambda self: self._read("world_from_cam"), doc="4 x 4 float64")

    def _size_attr(self, name):
        attrs = _handles.get(self.scene.path)[self._group].attrs
        if name not in attrs:
            raise BingraspFormatError(
                "%s: %s has no '%s' attribute" % (self.scene.path, self._group, name)
            )
        return int(attrs[name])

    @property
    def width(self):
        return self._size_attr("width")

    @property
    def height(self):
        return self._size_attr("height")

    @property
    def labels(self):
        """Label maps of the selected label set (scene file or sidecar): name -> array."""
        return _GroupMaps(self.scene.labels_path, self._group + "/labels", self)

    @property
    def scores(self):
        """Score maps (float16) of the selected label set: name -> array."""
        return _GroupMaps(self.scene.labels_path, self._group + "/scores", self)

    def __repr__(self):
        return "View(%s, %s)" % (self.scene.path, self.name)


class Scene:
    """One HDF5 scene file, optionally with its labels taken from a sidecar file."""

    def __init__(self, path, labels_path=None, index=None):
        self.path = os.fspath(path)
        self.labels_path = os.fspath(labels_path) if labels_path else self.path
        m = _SCENE_RE.search(os.path.basename(self.path))
        self._index = index if index is not None else (int(m.group(1)) if m else None)
        self._num_views = None

    def _file(self):
        f = _handles.get(self.path)
        _check_version(f, self.path)
        return f

    @property
    def index(self):
        if self._index is None:
            self._index = int(self._file().attrs["scene_index"])
        return self._index

    @property
    def attrs(self):
        """Root attributes: format_version, generator_version, git_sha, seed, config, ..."""
        return {
            k: (_attr_str(v) if isinstance(v, (bytes, str)) else v)
            for k, v in self._file().attrs.items()
        }

    @property
    def num_views(self):
        if self._num_views is None:
            f = self._file()
            if "views" not in f:
                raise BingraspFormatError("%s: has no 'views' group" % self.path)
            self._num_views = len(f["views"])
            if self.labels_path != self.path:
                side = _handles.get(self.labels_path)
                if "views" not in side:
                    raise BingraspFormatError("%s: has no 'views' group" % self.labels_path)
                n = len(side["views"])
                if n != self._num_views:
                    raise BingraspFormatError(
                        "%s: holds labels for %d views but %s has %d views"
                        % (self.labels_path, n, self.path, self._num_views)
                    )
        return self._num_views

    @property
    def views(self):
        return [View(self, i) for i in range(self.num_views)]

    @property
    def objects(self):
        g = self._file()["objects"]
        names = [_attr_str(x) for x in g["name"][()]]
        paths = [_attr_str(x) for x in g["mesh_path"][()]]
        shas = [_attr_str(x) for x in g["mesh_sha256"][()]]
        material, mass, scale = g["material"][()], g["mass_kg"][()], g["scale"][()]
        poses = g["world_from_object"][()]
        return [
            ObjectInfo(i + 1, names[i], paths[i], shas[i], int(material[i]), float(mass[i]),
                       float(scale[i]), poses[i])
            for i in range(len(names))
        ]

    def close(self):
        _handles.close_all()

    def __repr__(self):
        return "Scene(%s)" % self.path


def open_scene(path, labels=None):
    """Opens one scene file; `labels` is an optional sidecar file (scene_XXXXXX.labels.h5)."""
    s = Scene(path, labels)
    s.num_views  # validates the file (and the sidecar's view count) now
    return s


class LabelSet:
    """A folder of sidecar label files: LABELDIR/scene_XXXXXX.labels.h5."""

    def __init__(self, name, folder):
        self.name = name
        self.folder = os.fspath(folder)

    def path_for(self, scene_index):
        return os.path.join(self.folder, "scene_%06d.labels.h5" % scene_index)


def _parse_splits(raw, scene_files, manifest_path):
    """dataset.json `splits`: {name: [scene index | scene file, ...]} or {name: {"scenes": [...]}}."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise BingraspFormatError("%s: 'splits' must be an object name -> scenes" % manifest_path)
    by_index = {}
    for i, rel in enumerate(scene_files):
        m = _SCENE_RE.search(rel)
        by_index[int(m.group(1)) if m else i] = i
    by_file = {rel: i for i, rel in enumerate(scene_files)}
    out = {}
    for name, entries in raw.items():
        if isinstance(entries, dict):
            entries = entries.get("scenes", entries.get("scene_indices", entries.get("files")))
        if not isinstance(entries, list):
            raise BingraspFormatError(
                "%s: splits.%s must list scene indices or scene files" % (manifest_path, name)
            )
        rows = []
        for e in entries:
            if isinstance(e, int) and e in by_index:
                rows.append(by_index[e])
            elif isinstance(e, str) and e in by_file:
                rows.append(by_file[e])
            elif isinstance(e, str) and ("scenes/" + os.path.basename(e)) in by_file:
                rows.append(by_file["scenes/" + os.path.basename(e)])
            else:
                raise BingraspFormatError(
                    "%s: splits.%s names scene %r, which is not in scene_files"
                    % (manifest_path, name, e)
                )
        out[name] = rows
    return out


class Dataset:
    """A dataset folder: dataset.json + scenes/scene_XXXXXX.h5 (+ optional sidecar label sets).

    labels: "default" (the labels inside the scene files), the name of a label set (a folder
    DIR/labels/NAME, or one listed in dataset.json `label_sets`), or a path to a folder of
    sidecar files.
    """

    def __init__(self, root, labels="default"):
        self.root = os.fspath(root)
        if not os.path.isdir(self.root):
            raise BingraspFormatError("%s: no such dataset folder" % self.root)
        mpath = os.path.join(self.root, "dataset.json")
        self.manifest = {}
        if os.path.isfile(mpath):
            try:
                with open(mpath, "r", encoding="utf-8") as fh:
                    self.manifest = json.load(fh)
            except ValueError as e:
                raise BingraspFormatError("%s: malformed JSON (%s)" % (mpath, e)) from None
            if not isinstance(self.manifest, dict):
                raise BingraspFormatError(
                    "%s: expected a JSON object, got a %s" % (mpath, type(self.manifest).__name__)
                )
            if self.manifest.get("format_version") != FORMAT_VERSION:
                raise BingraspFormatError(
                    "%s: has format_version %r; this reader understands %d"
                    % (mpath, self.manifest.get("format_version"), FORMAT_VERSION)
                )
            if not isinstance(self.manifest.get("scene_files"), list):
                raise BingraspFormatError("%s: missing the list 'scene_files'" % mpath)
            files = list(self.manifest["scene_files"])
        else:
            sdir = os.path.join(self.root, "scenes")
            files = sorted(
                "scenes/" + n for n in (os.listdir(sdir) if os.path.isdir(sdir) else [])
                if _SCENE_RE.search(n)
            )
        if not files:
            raise BingraspFormatError("%s: holds no scene files" % self.root)
        self.scene_files = files
        self.label_set = self._resolve_label_set(labels)
        self.scenes = []
        for rel in files:
            path = os.path.join(self.root, rel)
            scene = Scene(path)
            if self.label_set is not None:
                side = self.label_set.path_for(scene.index)
                if not os.path.isfile(side):
                    raise BingraspFormatError(
                        "%s: label set '%s' has no sidecar for %s" % (side, self.label_set.name, rel)
                    )
                scene.labels_path = side
            self.scenes.append(scene)
        self.splits = _parse_splits(self.manifest.get("splits"), files, mpath)
        self._views = None

    def label_sets(self):
        """Names of the label sets available: "default" and every DIR/labels/NAME folder."""
        names = ["default"]
        ldir = os.path.join(self.root, "labels")
        if os.path.isdir(ldir):
            names += sorted(n for n in os.listdir(ldir) if os.path.isdir(os.path.join(ldir, n)))
        names += sorted(self.manifest.get("label_sets", {}) or {})
        return names

    def _resolve_label_set(self, labels):
        if labels in (None, "default"):
            return None
        listed = self.manifest.get("label_sets", {}) or {}
        if isinstance(listed, dict) and labels in listed:
            folder = listed[labels]
            folder = folder if os.path.isabs(folder) else os.path.join(self.root, folder)
            return LabelSet(labels, folder)
        named = os.path.join(self.root, "labels", str(labels))
        if os.path.isdir(named):
            return LabelSet(labels, named)
        if os.path.isdir(os.fspath(labels)):
            return LabelSet(os.path.basename(os.path.normpath(labels)), labels)
        raise BingraspFormatError(
            "%s: no label set '%s' (have: %s; or give a folder of scene_XXXXXX.labels.h5)"
            % (self.root, labels, ", ".join(self.label_sets()))
        )

    @property
    def views(self):
        """Every view of every scene, scene by scene."""
        if self._views is None:
            self._views = [v for s in self.scenes for v in s.views]
        return self._views

    def split(self, name):
        """The scenes of one split; "all" is every scene."""
        if name in (None, "all"):
            return list(self.scenes)
        if name not in self.splits:
            have = ", ".join(sorted(self.splits)) or "none (run `bingrasp-dataset split`)"
            where = "dataset.json" if self.manifest else "the folder (it has no dataset.json)"
            raise BingraspFormatError(
                "%s: no split '%s' in %s (have: %s; \"all\" is every scene)"
                % (self.root, name, where, have)
            )
        return [self.scenes[i] for i in self.splits[name]]

    @property
    def objects(self):
        """Distinct objects over the dataset: name -> material class (reads every scene)."""
        out = {}
        for s in self.scenes:
            for o in s.objects:
                out.setdefault(o.name, o.material)
        return out

    def __len__(self):
        return len(self.scenes)

    def __repr__(self):
        return "Dataset(%s, %d scenes)" % (self.root, len(self.scenes))


def open_dataset(path, labels="default"):
    """Opens a dataset folder (see `Dataset`)."""
    return Dataset(path, labels)
