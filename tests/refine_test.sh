#!/usr/bin/env bash
# Suction refinement never changes a label (issue 15 item 3): scenes made with the default
# config (annotate.refine_step: 2, a lattice then exact evaluation where it cannot copy)
# are re-labelled with refine_step 1 (every pixel exact); labels/suction and
# labels/suction_mode must be identical on every object pixel. On the sample objects and,
# when ../shared/data is present, on the real YCB scans.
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
}

check samples samples/objects.yaml 4
if [ -d ../shared/data/meshes/ycb-mini ]; then
  check ycb tests/ycb-mini.yaml 3
else
  echo "skip ycb: ../shared/data/meshes/ycb-mini is missing (see ../shared/data/README.md)"
fi
finish
