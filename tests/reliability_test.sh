#!/usr/bin/env bash
# Faults and damaged inputs through the command-line tools (issue 16): a full disk (a file
# size limit, RLIMIT_FSIZE with SIGXFSZ ignored, so it works as root without mounting),
# damaged scene files, capture scenes, read-only folders, meshes that are folders or FIFOs,
# and library chatter. Every case must end in exit 2 (bad input) or 1 (failure during work)
# with one message of ours: never a signal, never a temporary file left behind.
#   bash tests/reliability_test.sh BIN_DIR        (from the repository root; ctest does this)
set -euo pipefail

bin=${1:?usage: bash tests/reliability_test.sh BIN_DIR}
bin=$(cd "$bin" && pwd)
TEST_NAME=reliability
source "$(dirname "$0")/lib.sh"
chmod 755 "$tmp"  # the unprivileged cases below read from here
# with_file_limit KB CMD...: CMD may write no file larger than KB kibibytes (writes past it
# fail with EFBIG, as on a full disk).
with_file_limit() { bash -c 'trap "" XFSZ; ulimit -f "$0"; exec "$@"' "$@"; }
# as_nobody CMD...: runs CMD without root's bypass of file permissions (root only).
as_nobody() { setpriv --reuid=65534 --regid=65534 --clear-groups -- "$@"; }
can_drop_root() { [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null && as_nobody true 2>/dev/null; }
# h5edit FILE PYTHON: runs PYTHON with f = the open scene file (h5py, read-write).
h5edit() { /usr/bin/python3 -c "import h5py, numpy as np
with h5py.File('$1', 'r+') as f:
$(sed 's/^/    /' <<<"$2")"; }

gen="$bin/bingrasp-gen" ann="$bin/bingrasp-annotate" inspect="$bin/bingrasp-inspect"
ds="$tmp/ds"
expect_exit 0 "gen makes a one-scene dataset" "$gen" --config tests/gen-small.yaml --out "$ds" --jobs 2
scene="$ds/scenes/scene_000000.h5"

# ------------------------------------------------------------------ full disk (item 3)
test_full_disk() {
  local rc=0
  out=$(with_file_limit 200 "$gen" --config tests/gen-small.yaml --out "$tmp/full" --scenes 2 \
    --jobs 1 2>&1) || rc=$?
  if [ "$rc" -eq 1 ]; then pass "gen on a full disk exits 1 (no SIGSEGV at exit)"; else fail "gen on a full disk: exit $rc, expected 1" "$out"; fi
  expect_in "File too large" "gen says why the write failed"
  if tail -n 1 <<<"$out" | grep -qF "dataset.json not rebuilt: 0 of 2 scene file(s) complete"; then
    pass "gen's last line says dataset.json was not rebuilt"
  else
    fail "gen's last line says dataset.json was not written" "$out"
  fi
  # dataset.json exists from the start of a run (batch issue: it lists the planned scenes) and
  # must say the dataset is incomplete.
  if [ ! -e "$tmp/full/dataset.json" ] || grep -q '"complete": *false' "$tmp/full/dataset.json"; then
    pass "dataset.json does not pass an incomplete run as complete"
  else
    fail "dataset.json passes an incomplete run as complete" "$(cat "$tmp/full/dataset.json")"
  fi
  expect_no_temporaries "$tmp/full" "gen on a full disk leaves no temporary file"

  cp -r "$ds" "$tmp/ds_full"
  local before after
  before=$(sha256sum "$tmp/ds_full/scenes/scene_000000.h5")
  rc=0
  out=$(with_file_limit 200 "$ann" "$tmp/ds_full" --jobs 2 2>&1) || rc=$?
  if [ "$rc" -eq 1 ]; then pass "annotate on a full disk exits 1 (no SIGSEGV at exit)"; else fail "annotate on a full disk: exit $rc, expected 1" "$out"; fi
  expect_in "scene_000000.h5" "annotate on a full disk names the scene file"
  after=$(sha256sum "$tmp/ds_full/scenes/scene_000000.h5")
  if [ "$before" = "$after" ]; then pass "annotate on a full disk keeps the scene intact"; else fail "annotate on a full disk changed the scene"; fi
  expect_no_temporaries "$tmp/ds_full" "annotate on a full disk leaves no temporary file"
}

# ------------------------------------------------------ damaged scene files (items 4, 9)
test_damaged_scenes() {
  python_h5py "damaged-scene cases" || return 0
  local s="$tmp/nan_k.h5"
  cp "$scene" "$s"
  h5edit "$s" "f['/views/000/K'][0, 0] = np.nan"
  expect_exit 2 "inspect refuses fx nan" "$inspect" "$s"
  expect_in "$s: /views/000/K: fx nan" "inspect names the file and dataset"
  expect_exit 2 "annotate refuses fx nan (no Embree assertion)" "$ann" "$s" --jobs 2

  s="$tmp/zero_k.h5"
  cp "$scene" "$s"
  h5edit "$s" "f['/views/001/K'][...] = np.zeros((3, 3))"
  expect_exit 2 "annotate refuses an all-zero K" "$ann" "$s" --jobs 2
  expect_in "/views/001/K" "the all-zero K is named"

  s="$tmp/nan_pose.h5"
  cp "$scene" "$s"
  h5edit "$s" "f['/views/000/world_from_cam'][1, 3] = np.nan"
  expect_exit 2 "annotate refuses a NaN camera pose" "$ann" "$s" --jobs 2
  expect_in "/views/000/world_from_cam" "the NaN pose is named"

  s="$tmp/small_depth_gt.h5"
  cp "$scene" "$s"
  h5edit "$s" "del f['/views/000/depth_gt']
f['/views/000'].create_dataset('depth_gt', data=np.zeros((100, 7), np.float32))"
  expect_exit 2 "inspect refuses a 100x7 depth_gt" "$inspect" "$s"
  expect_in "/views/000/depth_gt: is 100x7 but the view is 240x320" "the bad shape is named"

  s="$tmp/no_depth.h5"
  cp "$scene" "$s"
  h5edit "$s" "del f['/views/001/depth']"
  expect_exit 2 "annotate refuses a scene without depth" "$ann" "$s" --jobs 2
  expect_in "/views/001/depth: is missing" "the missing dataset is named"

  s="$tmp/ids.h5"
  cp "$scene" "$s"
  h5edit "$s" "d = f['/views/000/instance'][...]; d[0, 0] = 99; del f['/views/000/instance']
f['/views/000'].create_dataset('instance', data=d)"
  expect_exit 2 "inspect refuses instance ids beyond the objects" "$inspect" "$s"
  expect_in "holds instance id 99" "the bad instance id is named"

  s="$tmp/no_views.h5"
  cp "$scene" "$s"
  h5edit "$s" "del f['/views/000']; del f['/views/001']"
  expect_exit 2 "inspect refuses a scene with no views" "$inspect" "$s"

  s="$tmp/lost_manifest.h5"
  cp "$scene" "$s"
  h5edit "$s" "f.attrs['manifest'] = 'nowhere/objects.yaml'"
  expect_exit 2 "annotate with a missing manifest" "$ann" "$s" --jobs 2
  expect_in "$s" "the missing manifest's message names the scene file"

  s="$tmp/capture.h5"
  cp "$scene" "$s"
  h5edit "$s" "f.attrs['generator_version'] = 'bingrasp-reproject 0.1.0'
for k in ('name', 'mesh_path', 'mesh_sha256'):
    del f['/objects/' + k]; f['/objects'].create_dataset(k, (0,), dtype=h5py.string_dtype())
for k, t in (('material', np.uint8), ('mass_kg', np.float64), ('scale', np.float64),
             ('penetration_m', np.float64), ('float_m', np.float64)):
    del f['/objects/' + k]; f['/objects'].create_dataset(k, (0,), dtype=t)
del f['/objects/world_from_object']; f['/objects'].create_dataset('world_from_object', (0, 4, 4))
for v in ('000', '001'):
    for k in ('depth_gt', 'instance', 'normals', 'material'):
        del f['/views/' + v + '/' + k]"
  expect_exit 0 "inspect reads a capture scene" "$inspect" "$s"
  expect_exit 2 "annotate refuses a capture scene (reproject --hdf5)" "$ann" "$s" --jobs 2
  expect_in "$s: is a capture scene" "the capture scene's message names the file"
}

# ------------------------------------------------------- permissions (items 9, 12)
test_permissions() {
  mkdir -p "$tmp/ro/scenes"
  cp "$scene" "$tmp/ro/scenes/"
  chmod 644 "$tmp/ro/scenes/scene_000000.h5"
  local ann_cmd=("$ann" "$tmp/ro/scenes/scene_000000.h5" --jobs 2)
  if [ "$(id -u)" -ne 0 ]; then
    chmod 555 "$tmp/ro/scenes"
    expect_exit 2 "annotate refuses a read-only folder before the work" "${ann_cmd[@]}"
    chmod 755 "$tmp/ro/scenes"
  elif can_drop_root; then
    expect_exit 2 "annotate refuses a read-only folder before the work" as_nobody "${ann_cmd[@]}"
  else
    echo "skip read-only cases: root without setpriv"
    return
  fi
  expect_in "folder is not writable" "the read-only folder is named"
  expect_not_in "suction:" "no labelling was done first"

  cp "$scene" "$tmp/ro/locked.h5"
  chmod 600 "$tmp/ro/locked.h5"
  if [ "$(id -u)" -ne 0 ]; then chmod 000 "$tmp/ro/locked.h5"; fi
  if [ "$(id -u)" -eq 0 ]; then
    expect_exit 2 "inspect of an unreadable scene file" as_nobody "$inspect" "$tmp/ro/locked.h5"
  else
    expect_exit 2 "inspect of an unreadable scene file" "$inspect" "$tmp/ro/locked.h5"
  fi
  expect_in "Permission denied" "unreadable is not called 'not an HDF5 file'"
}

# ------------------------------------------------------------- meshes, images (items 1, 2, 9)
test_meshes_and_images() {
  mkdir -p "$tmp/m/folder.obj"
  expect_exit 2 "inspect --mesh of a folder" "$inspect" --mesh "$tmp/m/folder.obj"
  expect_in "is a directory" "a folder is not called 'not found'"
  mkfifo "$tmp/m/pipe.stl"
  expect_exit 2 "inspect --mesh of a FIFO (no blocking)" timeout 20 "$inspect" --mesh "$tmp/m/pipe.stl"
  expect_in "not a regular file" "a FIFO is not called 'not found'"
  printf 'PK\003\004zipzipzip' >"$tmp/m/part.3mf"
  expect_exit 2 "inspect --mesh of a 3MF" "$inspect" --mesh "$tmp/m/part.3mf"
  expect_in "unsupported mesh format '.3mf'" "3MF is refused before assimp"
  printf 'ply\nformat ascii 1.0\nelement vertex 400000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n' >"$tmp/m/huge.ply"
  expect_exit 2 "inspect --mesh of a PLY declaring 4e8 vertices (no hang)" timeout 20 "$inspect" --mesh "$tmp/m/huge.ply"

  cp samples/meshes/tea_box.obj samples/meshes/tea_box.mtl "$tmp/m/"
  head -c 300 samples/meshes/tea_box.png >"$tmp/m/tea_box.png"
  expect_exit 2 "inspect --mesh with a truncated texture" "$inspect" --mesh "$tmp/m/tea_box.obj"
  expect_in "tea_box.png: truncated PNG" "the truncated texture is named in our words"
  expect_not_in "libpng" "no libpng chatter"

  : >"$tmp/m/a_file"
  expect_exit 2 "gen --out FILE" "$gen" --config tests/gen-small.yaml --out "$tmp/m/a_file"
  expect_in "is not a folder" "--out FILE says it is a file"
}

# ------------------------------------------- annotate on unfinished or damaged datasets (6, 7)
# sums DIR: sha256 of every file a re-label could change (scenes, dataset.json).
sums() { (cd "$1" && sha256sum dataset.json scenes/*.h5 2>/dev/null); }
test_relabel_safety() {
  python_h5py "relabel-safety cases" || return 0
  local three="$tmp/three" before
  expect_exit 0 "gen makes a three-scene dataset" "$gen" --config tests/gen-small.yaml --out "$three" --scenes 3 --jobs 2
  # 6. A dataset gen is still writing: its writers lock is held (as gen holds it: a shared
  # record lock on byte 0 of .bingrasp.lock, which conflicts with annotate's exclusive one).
  cp -r "$three" "$tmp/writing"
  /usr/bin/python3 -c "
import fcntl, os, sys, time
f = open(sys.argv[1] + '/.bingrasp.lock', 'a+')
fcntl.lockf(f, fcntl.LOCK_SH, 1, 0)
open(sys.argv[1] + '/.held', 'w').close()
time.sleep(30)" "$tmp/writing" &
  local holder=$!
  for _ in $(seq 100); do [ -e "$tmp/writing/.held" ] && break; sleep 0.1; done
  before=$(sums "$tmp/writing")
  expect_exit 2 "annotate refuses a dataset gen is writing" "$ann" "$tmp/writing" --jobs 2
  expect_in "is writing this dataset" "it says another run is writing it"
  expect_exit 2 "annotate of one scene of it is refused too" "$ann" "$tmp/writing/scenes/scene_000001.h5" --jobs 2
  if [ "$before" = "$(sums "$tmp/writing")" ]; then pass "the dataset being written is unchanged"; else fail "annotate changed a dataset being written"; fi
  kill "$holder" 2>/dev/null || true
  wait "$holder" 2>/dev/null || true
  # ... or whose run died before its dataset.json: refused unless --partial.
  cp -r "$three" "$tmp/unfinished"
  rm "$tmp/unfinished/dataset.json"
  expect_exit 2 "annotate refuses a dataset without dataset.json" "$ann" "$tmp/unfinished" --jobs 2
  expect_in "--partial" "it names --partial"
  expect_exit 0 "annotate --partial labels the scene files present" "$ann" "$tmp/unfinished" --partial --jobs 2
  expect_in "3 scenes" "all three scenes labelled"
  cp -r "$three" "$tmp/incomplete"
  /usr/bin/python3 -c "
import json, sys
p = sys.argv[1] + '/dataset.json'; d = json.load(open(p))
d['complete'] = False; d['missing_scenes'] = [3]
json.dump(d, open(p, 'w'))" "$tmp/incomplete"
  expect_exit 2 "annotate refuses a dataset.json that says complete: false" "$ann" "$tmp/incomplete" --jobs 2
  expect_in "missing scenes 3" "it names the missing scene"

  # 7. One damaged scene: nothing is re-labelled, dataset.json keeps its gripper.
  cp -r "$three" "$tmp/bad_meta"
  h5edit "$tmp/bad_meta/scenes/scene_000002.h5" "f['/views/001/world_from_cam'][0, 3] = np.nan"
  before=$(sums "$tmp/bad_meta")
  expect_exit 2 "annotate of a dataset with a damaged third scene" "$ann" "$tmp/bad_meta" --gripper samples/gripper-15mm-cup.yaml --jobs 2
  expect_in "scene_000002.h5" "the damaged scene is named"
  if [ "$before" = "$(sums "$tmp/bad_meta")" ]; then pass "no scene re-labelled before the damaged one was found"; else fail "a damaged scene left the dataset half re-labelled"; fi
  expect_no_temporaries "$tmp/bad_meta" "no temporary file left"
  # Damage found only while labelling (a corrupt image chunk of the last scene): the scenes
  # done before it are not replaced either.
  cp -r "$three" "$tmp/bad_chunk"
  /usr/bin/python3 -c "
import h5py, sys
p = sys.argv[1]
with h5py.File(p, 'r') as f:
    info = f['/views/001/depth_gt'].id.get_chunk_info(0)
with open(p, 'r+b') as raw:
    raw.seek(info.byte_offset + 16)
    raw.write(b'\xff' * min(64, info.size - 16))" "$tmp/bad_chunk/scenes/scene_000002.h5"
  before=$(sums "$tmp/bad_chunk")
  expect_exit 2 "annotate of a dataset whose last scene has a corrupt chunk" "$ann" "$tmp/bad_chunk" --gripper samples/gripper-15mm-cup.yaml --jobs 2
  expect_in "scene_000002.h5" "the corrupt scene is named"
  if [ "$before" = "$(sums "$tmp/bad_chunk")" ]; then pass "all or nothing: scenes 0 and 1 keep their labels"; else fail "a corrupt chunk left the dataset half re-labelled"; fi
  expect_no_temporaries "$tmp/bad_chunk" "no temporary file left after the failed re-label"
  # Sidecar label sets: the scene files are never touched; a failed run leaves no sidecar.
  before=$(sums "$tmp/bad_chunk")
  expect_exit 2 "annotate --out on the corrupt dataset" "$ann" "$tmp/bad_chunk" --out "$tmp/bad_chunk/labels/cup15" --gripper samples/gripper-15mm-cup.yaml --jobs 2
  if [ -z "$(ls -A "$tmp/bad_chunk/labels/cup15")" ]; then pass "a failed sidecar run leaves no sidecar"; else fail "a failed sidecar run left files" "$(ls "$tmp/bad_chunk/labels/cup15")"; fi
  if [ "$before" = "$(sums "$tmp/bad_chunk")" ]; then pass "annotate --out never changes the scene files"; else fail "annotate --out changed scene files"; fi
}

test_full_disk
test_damaged_scenes
test_relabel_safety
test_permissions
test_meshes_and_images
finish
