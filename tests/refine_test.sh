#!/usr/bin/env bash
# Suction refinement never changes a label (issue 15 item 3): scenes made with the default
# config (annotate.refine_step: 2, a lattice then exact evaluation where it cannot copy)
# are re-labelled with refine_step 1 (every pixel exact); labels/suction and
# labels/suction_mode must be identical on every object pixel.
# Finger refinement (annotate.finger_label.refine_step: 2, issue 14) keeps the exact labels
# of every pixel it evaluates and copies the others from agreeing lattice cells: against
# finger_label.refine_step 1, the lattice pixels (even u and v) must be identical in
# labels/finger, finger_angles and finger_push and in scores/finger_width and finger_depth,
# and at most 0.25 % of all object pixels may differ in a label (measured: 0.01 to 0.09 %).
# On the sample objects and, when ../shared/data is present, on the real YCB scans.
#   bash tests/refine_test.sh BIN_DIR        (run from the repository root; ctest does this)
set -euo pipefail

bin=${1:?usage: bash tests/refine_test.sh BIN_DIR}
bin=$(cd "$bin" && pwd)
TEST_NAME=refine-test
source "$(dirname "$0")/lib.sh"

# Compares the scene files' labels (refine 2) with the sidecar set (refine 1).
compare() {
  /usr/bin/python3 - "$2" "$3" <<'EOF'
import glob, os, sys
import h5py, numpy as np
ds, side = sys.argv[1], sys.argv[2]
objects = differ = 0
for path in sorted(glob.glob(os.path.join(ds, "scenes", "scene_*.h5"))):
    exact = os.path.join(side, os.path.basename(path)[:-3] + ".labels.h5")
    with h5py.File(path, "r") as a, h5py.File(exact, "r") as b:
        for v in a["views"]:
            on = a["views"][v]["instance"][()] > 0
            objects += int(on.sum())
            for name in ("suction", "suction_mode"):
                x = a["views"][v]["labels"][name][()]
                y = b["views"][v]["labels"][name][()]
                d = (x != y) & on
                differ += int(d.sum())
                for row, col in list(zip(*np.nonzero(d)))[:3]:
                    print(f"  {os.path.basename(path)} view {v} {name} ({col}, {row}): "
                          f"refine 2 {x[row, col]}, refine 1 {y[row, col]}")
print(f"{objects} object pixels, {differ} label pixels differ")
sys.exit(0 if differ == 0 and objects > 10000 else 1)
EOF
}

# Compares the scene files' finger labels (refine 2) with the sidecar set (refine 1).
compare_finger() {
  /usr/bin/python3 - "$1" "$2" <<'EOF'
import glob, os, sys
import h5py, numpy as np
ds, side = sys.argv[1], sys.argv[2]
objects = differ = lattice_differ = 0
for path in sorted(glob.glob(os.path.join(ds, "scenes", "scene_*.h5"))):
    exact = os.path.join(side, os.path.basename(path)[:-3] + ".labels.h5")
    with h5py.File(path, "r") as a, h5py.File(exact, "r") as b:
        n = len(a["objects"]["name"])
        for v in a["views"]:
            inst = a["views"][v]["instance"][()]
            on = (inst >= 1) & (inst <= n)
            lattice = np.zeros_like(on)
            lattice[::2, ::2] = True
            objects += int(on.sum())
            d = np.zeros_like(on)
            for group, name in (("labels", "finger"), ("labels", "finger_angles"),
                                ("labels", "finger_push"), ("scores", "finger_width"),
                                ("scores", "finger_depth")):
                x = a["views"][v][group][name][()]
                y = b["views"][v][group][name][()]
                dn = (x != y) & on
                if group == "labels":
                    d |= dn
                bad = dn & lattice
                lattice_differ += int(bad.sum())
                for row, col in list(zip(*np.nonzero(bad)))[:3]:
                    print(f"  {os.path.basename(path)} view {v} {name} ({col}, {row}): "
                          f"refine 2 {x[row, col]}, refine 1 {y[row, col]} on the lattice")
            differ += int(d.sum())
share = 100.0 * differ / max(objects, 1)
print(f"{objects} object pixels, lattice differs at {lattice_differ}, "
      f"labels differ at {differ} ({share:.3f} %)")
sys.exit(0 if lattice_differ == 0 and share <= 0.25 and objects > 10000 else 1)
EOF
}

check() {
  local name=$1 objects=$2 views=$3
  local ds="$tmp/$name"
  expect_exit 0 "$name: gen with the default config (refine_step 2)" \
    "$bin/bingrasp-gen" --config samples/gen.yaml --objects "$objects" --out "$ds" --scenes 1 \
    --jobs 2 --quiet --set camera.views="$views"
  expect_exit 0 "$name: re-label every pixel exactly (refine_step 1)" \
    "$bin/bingrasp-annotate" "$ds" --out "$ds/labels/exact" --jobs 2 \
    --set annotate.refine_step=1 --set 'annotate.labelers=[suction]'
  if python_h5py "$name: labels compared"; then
    if out=$(compare "$name" "$ds" "$ds/labels/exact" 2>&1); then
      pass "$name: refine 2 == refine 1 on every object pixel ($(tail -1 <<<"$out"))"
    else
      fail "$name: refine 2 differs from refine 1" "$out"
    fi
  fi
  expect_exit 0 "$name: re-label the finger exactly (finger_label.refine_step 1)" \
    "$bin/bingrasp-annotate" "$ds" --out "$ds/labels/finger-exact" --jobs 2 \
    --set annotate.finger_label.refine_step=1 --set 'annotate.labelers=[finger]'
  if python_h5py "$name: finger labels compared"; then
    if out=$(compare_finger "$ds" "$ds/labels/finger-exact" 2>&1); then
      pass "$name: finger refine 2 keeps the lattice exact and differs rarely ($(tail -1 <<<"$out"))"
    else
      fail "$name: finger refine 2 differs from refine 1 beyond the bound" "$out"
    fi
  fi
}

check samples samples/objects.yaml 4
if [ -d ../shared/data/meshes/ycb-mini ]; then
  check ycb tests/ycb-mini.yaml 3
else
  echo "skip ycb: ../shared/data/meshes/ycb-mini is missing (see ../shared/data/README.md)"
fi
finish
