#!/usr/bin/env bash
# End-to-end checks of the command-line tools: exit codes (0 ok, 1 work failure, 2 bad
# input), messages that name the bad file, and outputs other programs can read.
#   bash tests/cli_test.sh BIN_DIR        (run from the repository root; ctest does this)
# Each tool has one function test_<tool>; add yours below the existing ones and call it at
# the bottom. Helpers: expect_exit CODE NAME CMD... (output in $out), expect_in TEXT NAME.
set -euo pipefail

bin=${1:?usage: bash tests/cli_test.sh BIN_DIR}
bin=$(cd "$bin" && pwd)
repo=$(pwd)
TEST_NAME=cli-test
source "$(dirname "$0")/lib.sh"
# ---------------------------------------------------------------- bingrasp-inspect (formats)
test_inspect() {
  local inspect="$bin/bingrasp-inspect" samples="$bin/bingrasp-make-samples"
  local scene="$tmp/inspect/scene_000000.h5"
  mkdir -p "$tmp/inspect/dataset/scenes"

  expect_exit 0 "make-samples writes an example scene" \
    "$samples" --out samples --example-scene "$scene"
  expect_exit 0 "inspect a scene file" "$inspect" "$scene"
  expect_in "objects: 5" "inspect lists the objects"
  expect_in "labels/suction: background" "inspect gives label class fractions"
  expect_in "metallic" "inspect names materials"
  expect_in "physics: settled" "inspect shows the physics outcome"
  expect_in "config (resolved" "inspect prints the config"

  expect_exit 0 "inspect --json" "$inspect" "$scene" --json
  if python_h5py "inspect --json"; then
    if /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); assert len(d["scenes"][0]["objects"]) == 5' <<<"$out"; then
      pass "inspect --json is valid JSON"
    else
      fail "inspect --json is valid JSON" "$out"
    fi
  fi

  cp "$scene" "$tmp/inspect/dataset/scenes/"
  expect_exit 0 "inspect a dataset folder without dataset.json" "$inspect" "$tmp/inspect/dataset"
  expect_in "1 scene file(s)" "inspect finds scenes/*.h5"

  expect_exit 0 "inspect --mesh of a sample" "$inspect" --mesh samples/meshes/mug.obj
  expect_in "watertight  yes" "inspect --mesh reports watertightness"
  expect_in "volume" "inspect --mesh reports mass properties"
  expect_exit 0 "inspect --mesh with --unit mm" "$inspect" --mesh samples/meshes/soda_can.stl --unit mm
  expect_exit 2 "inspect --mesh with the wrong unit" "$inspect" --mesh samples/meshes/soda_can.stl
  expect_in "is the unit 'mm'?" "wrong unit: the message suggests the right one"
  expect_exit 2 "inspect --mesh of a missing file" "$inspect" --mesh "$tmp/no_such_mesh.obj"
  expect_in "no_such_mesh.obj" "missing mesh: the message names it"
  expect_exit 2 "inspect --mesh with an unknown unit" "$inspect" --mesh samples/meshes/mug.obj --unit parsec
  printf 'v 0 0 0\nv 1 0 0\nf 1 2 7\n' >"$tmp/broken.obj"
  expect_exit 2 "inspect --mesh of a broken OBJ" "$inspect" --mesh "$tmp/broken.obj"
  expect_in "broken.obj" "broken mesh: the message names it"

  expect_exit 0 "inspect --manifest of the samples" "$inspect" --manifest samples/objects.yaml
  expect_in "all loaded" "inspect --manifest loads every object"
  printf 'objects:\n  - name: a\n    mesh: samples/meshes/mug.obj\n    mass_kgg: 1\n' >"$tmp/bad.yaml"
  expect_exit 2 "inspect --manifest with a misspelt key" "$inspect" --manifest "$tmp/bad.yaml"
  expect_in "bad.yaml:4: key 'objects[0].mass_kgg'" "bad manifest: the message names file, line and key"

  expect_exit 2 "inspect a missing scene" "$inspect" "$tmp/none.h5"
  echo "not hdf5" >"$tmp/fake.h5"
  expect_exit 2 "inspect a file that is not HDF5" "$inspect" "$tmp/fake.h5"
  expect_in "not an HDF5 file" "not HDF5: the message says so"
  expect_exit 2 "inspect with an unknown option" "$inspect" --bogus
  expect_exit 2 "inspect with nothing to inspect" "$inspect"
  expect_exit 0 "inspect --help" "$inspect" --help
  expect_in "kg/m^3" "--help gives units"
  expect_in "=1000" "--help gives defaults"

  # The committed samples are exactly what the generator makes (same bytes every run).
  expect_exit 0 "make-samples into a temporary folder" "$samples" --out "$tmp/samples"
  if diff -r -q "$tmp/samples/meshes" samples/meshes >/dev/null &&
    cmp -s "$tmp/samples/objects.yaml" samples/objects.yaml; then
    pass "samples/ is up to date with bingrasp-make-samples"
  else
    fail "samples/ differs from bingrasp-make-samples output: run scripts/make-samples" \
      "$(diff -r -q "$tmp/samples" samples 2>&1 | grep -v 'Only in samples' || true)"
  fi

  # Other programs read the scene file as an ordinary HDF5 file (float16, shuffle + deflate).
  if python_h5py "h5py reads the scene file"; then
    if out=$(/usr/bin/python3 - "$scene" 2>&1 <<'PY'
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
assert f.attrs["format_version"] == 1
v = f["views/000"]
assert v["normals"].dtype == np.float16, v["normals"].dtype
assert v["scores/seal"].dtype == np.float16
assert v["rgb"].shape == (48, 64, 3) and v["rgb"].dtype == np.uint8
assert v["rgb"].chunks == v["rgb"].shape, v["rgb"].chunks
assert v["depth"].compression == "gzip" and v["depth"].shuffle
assert abs(float(v["depth_gt"][0, 0]) - 0.8) < 1e-6
assert np.all(v["normals"][..., 2] == -1)
assert f["objects/world_from_object"].shape == (5, 4, 4)
assert f["objects"].attrs["settled"] == 1
print("h5py ok")
PY
    ); then
      pass "h5py reads the scene file (float16, chunks, shuffle + gzip)"
    else
      fail "h5py reads the scene file" "$out"
    fi
  fi
}

# ---------------------------------------------------------------- other tools: append here

# ---------------------------------------------------------------- bingrasp-reproject (reproject)
test_reproject() {
  local rep="$bin/bingrasp-reproject" cap="$repo/../shared/data/captures/7scenes-chess-16"
  local label="$repo/samples/labelme/7scenes-chess-frame-000150.json"
  expect_exit 0 "reproject --help" "$rep" --help
  expect_in "(1000 = mm, 4000 = L515)" "reproject --help gives depth units"
  expect_in "--tau-min-m" "reproject --help lists the tolerance option (SI: metres)"
  expect_in "--refine" "reproject --help lists the pose refinement modes"
  expect_exit 2 "reproject with --capture a file" "$rep" --capture "$label" --label "$label" --out "$tmp/r0"
  expect_in "is a file, expected a capture folder" "--capture FILE: the message says it is a file"
  expect_exit 2 "reproject with an unknown option" "$rep" --bogus
  expect_exit 2 "reproject of a missing capture" "$rep" --capture "$tmp/nope" --label "$label" --out "$tmp/r0"
  expect_in "nope" "missing capture: the message names it"
  if [ ! -d "$cap" ]; then
    echo "skip reproject end-to-end: 7-Scenes sample missing at $cap"
    return
  fi
  expect_exit 0 "reproject the 7-Scenes sample from a LabelMe label" \
    "$rep" --capture "$cap" --label "$label" --out "$tmp/r1" --jobs 2
  expect_in "frame-000165" "reproject table lists every frame"
  local n
  n=$(ls "$tmp/r1" | grep -c '\.overlay\.png$' || true)
  if [ "$n" -eq 16 ]; then pass "reproject writes 16 overlays"; else fail "reproject writes 16 overlays (found $n)"; fi
  if [ -f "$tmp/r1/frame-000151.suction.png" ] && [ -f "$tmp/r1/frame-000151.finger_angles.png" ] &&
    [ -f "$tmp/r1/report.json" ] && [ -f "$tmp/r1/config.yaml" ]; then
    pass "reproject writes labels, report and config"
  else
    fail "reproject writes labels, report and config" "$(ls "$tmp/r1")"
  fi
  expect_exit 2 "reproject into a non-empty folder" "$rep" --capture "$cap" --label "$label" --out "$tmp/r1"
  expect_in "--overwrite" "non-empty output: the message says how to replace it"

  sed 's/"imageWidth": 640/"imageWidth": 320/' "$label" >"$tmp/small.json"
  expect_exit 2 "reproject with a label of the wrong size" \
    "$rep" --capture "$cap" --label "$tmp/small.json" --out "$tmp/r2"
  expect_in "small.json" "wrong-size label: the message names it"
  sed 's/suction_success+finger_failure/suction_sucess/' "$label" >"$tmp/typo.json"
  expect_exit 2 "reproject with an unknown LabelMe label" \
    "$rep" --capture "$cap" --label "$tmp/typo.json" --out "$tmp/r3"
  expect_in "suction_sucess" "unknown label: the message names it"
  mkdir -p "$tmp/cap"
  cp "$cap"/* "$tmp/cap/"
  chmod u+w "$tmp/cap"/*
  rm "$tmp/cap/frame-000158.pose.txt"
  expect_exit 2 "reproject with a frame without pose" \
    "$rep" --capture "$tmp/cap" --label "$label" --out "$tmp/r4"
  expect_in "frame-000158.pose.txt" "frame without pose: the message names the file"
  if [ ! -e "$tmp/r4" ]; then pass "bad input leaves no output folder"; else fail "bad input left $tmp/r4"; fi
  # Batch: a good copy and the capture without a pose; the good one finishes, exit 1.
  mkdir -p "$tmp/batch/good"
  cp "$cap"/* "$tmp/batch/good/"
  cp "$label" "$tmp/batch/good/"
  mv "$tmp/cap" "$tmp/batch/bad"
  cp "$label" "$tmp/batch/bad/"
  expect_exit 1 "reproject --batch with one failing capture" \
    "$rep" --batch "$tmp/batch" --out "$tmp/rb" --jobs 2
  expect_in "frame-000158.pose.txt" "batch: the failing capture's error names the file"
  if [ -f "$tmp/rb/summary.json" ] && [ -f "$tmp/rb/good/report.json" ] && [ ! -e "$tmp/rb/bad" ]; then
    pass "batch writes the good capture and the summary"
  else
    fail "batch writes the good capture and the summary" "$(ls -R "$tmp/rb" | head)"
  fi
}

# ------------------------------------------- bingrasp-gen + bingrasp-annotate (gen, annotate)
test_gen_annotate() {
  local gen="$bin/bingrasp-gen" ann="$bin/bingrasp-annotate" inspect="$bin/bingrasp-inspect"
  local cfg="$repo/tests/gen-small.yaml" ds="$tmp/gen/ds"
  export BINGRASP_CACHE_DIR="$tmp/gen/cache"
  expect_exit 0 "gen makes a small dataset with previews" \
    "$gen" --config "$cfg" --out "$ds" --preview --jobs 2
  expect_in "1 settled" "gen reports the scene settled"
  local scene="$ds/scenes/scene_000000.h5"
  if [ -f "$scene" ] && [ -f "$ds/dataset.json" ]; then pass "gen wrote the scene and dataset.json"; else fail "gen outputs missing" "$(ls -R "$ds")"; fi
  local png
  for png in rgb depth instance suction finger; do
    if [ -s "$ds/scenes/scene_000000_view01_$png.png" ]; then pass "preview $png written"; else fail "preview $png missing"; fi
  done
  expect_exit 0 "gen again with the same seed, on one job" \
    "$gen" --config "$cfg" --out "$tmp/gen/again" --jobs 1
  if cmp -s "$scene" "$tmp/gen/again/scenes/scene_000000.h5"; then pass "same seed gives the same bytes"; else fail "same seed gave different bytes"; fi
  expect_exit 0 "gen with another seed" "$gen" --config "$cfg" --out "$tmp/gen/other" --seed 8
  if ! cmp -s "$scene" "$tmp/gen/other/scenes/scene_000000.h5"; then pass "another seed gives another scene"; else fail "another seed gave the same scene"; fi

  expect_exit 0 "inspect the generated dataset" "$inspect" "$ds"
  expect_in "labels/suction" "the dataset has suction labels"
  expect_in "labels/finger" "the dataset has finger labels"
  if python_h5py "h5py check of the generated scene"; then
    if /usr/bin/python3 - "$scene" <<'PY'
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
v = f["views/001"]
assert v["rgb"].shape == (240, 320, 3) and v["rgb"].dtype == np.uint8
assert v["depth"].dtype == np.float32 and v["normals"].dtype == np.float16
inst, suction = v["instance"][()], v["labels/suction"][()]
assert ((inst > 0) == np.isin(suction, [1, 2])).all(), "suction labels cover exactly the object pixels"
assert set(np.unique(v["labels/finger"][()])) <= {0, 1, 2}
assert v["labels/finger_angles"].dtype == np.uint16
gt = v["depth_gt"][()]
assert abs(np.median(gt[gt > 0]) - 0.6) < 0.3, "the camera sits 0.45-0.75 m above the floor"
PY
    then pass "h5py reads views and labels consistent with the instance map"; else fail "h5py check of the generated scene"; fi
  fi

  # Re-labelling with the gripper that made the labels reproduces them; with a 15 mm cup
  # (instead of 30 mm) the suction labels move, on the same object pixels.
  cp -r "$ds" "$tmp/gen/same"
  expect_exit 0 "annotate re-labels with the default gripper" "$ann" "$tmp/gen/same"
  local same_summary=$out
  cp -r "$ds" "$tmp/gen/cup15"
  expect_exit 0 "annotate re-labels with a 15 mm cup" \
    "$ann" "$tmp/gen/cup15" --gripper "$repo/samples/gripper-15mm-cup.yaml"
  expect_in "success" "annotate reports the success fraction"
  if [ "$(grep '^suction:' <<<"$same_summary")" != "$(grep '^suction:' <<<"$out")" ]; then
    pass "the 15 mm cup changes the suction tally"
  else
    fail "the 15 mm cup left the suction tally unchanged" "$out"
  fi
  if python_h5py "15 mm re-label compared pixel by pixel"; then
    if out=$(/usr/bin/python3 - "$scene" "$tmp/gen/same/scenes/scene_000000.h5" \
      "$tmp/gen/cup15/scenes/scene_000000.h5" 2>&1 <<'PY'
import sys, h5py, numpy as np
gen, same, cup15 = (h5py.File(p, "r") for p in sys.argv[1:4])
changed = 0
for name in gen["views"]:
    a, b, c = (f["views/" + name + "/labels/suction"][()] for f in (gen, same, cup15))
    assert (a == b).all(), name + ": re-labelling with the same gripper changed labels/suction"
    assert ((a > 0) == (c > 0)).all(), name + ": the 15 mm cup changed which pixels are objects"
    changed += int((a != c).sum())
assert changed > 0, "the 15 mm cup changed no suction label"
print(changed, "pixels changed")
PY
    ); then
      pass "15 mm cup: same object pixels, suction labels changed ($out)"
    else
      fail "15 mm re-label compared pixel by pixel" "$out"
    fi
  fi
  if python_h5py "label 0 <=> instance 0"; then
    # Labels come from the primary hits behind the instance map (one cast, shared): on every
    # view, from gen and after re-labelling, a label is background exactly where instance is 0.
    if /usr/bin/python3 - "$scene" "$tmp/gen/same/scenes/scene_000000.h5" "$tmp/gen/cup15/scenes/scene_000000.h5" <<'PY'
import sys, h5py, numpy as np
for path in sys.argv[1:]:
    with h5py.File(path, "r") as f:
        for name, v in f["views"].items():
            inst = v["instance"][()] > 0
            for label in ("suction", "finger"):
                l = v["labels/" + label][()]
                bad = int(((l != 0) != inst).sum())
                assert bad == 0, f"{path} view {name} {label}: {bad} pixels break label 0 <=> instance 0"
PY
    then pass "label 0 <=> instance 0 on every view (gen and re-labelled)"; else fail "label 0 <=> instance 0"; fi
  fi
  # Gripper provenance: without --gripper, the gripper the labels were made with.
  expect_exit 0 "annotate without --gripper re-labels one scene of the 15 mm dataset" \
    "$ann" "$tmp/gen/cup15/scenes/scene_000000.h5"
  expect_in "rec-gripper-15mm-cup" "it reuses the recorded gripper, not the default"
  mkdir -p "$tmp/gen/loose" && cp "$tmp/gen/cup15/scenes/scene_000000.h5" "$tmp/gen/loose/"
  expect_exit 0 "annotate of a loose scene file without --gripper" \
    "$ann" "$tmp/gen/loose/scene_000000.h5" --objects "$repo/samples/objects.yaml"
  expect_in "rec-gripper-15mm-cup" "a loose file is re-labelled with the gripper its labels record"

  # A scene recorded before annotate.labelers (annotate: suction: true, finger: true) can
  # still be re-labelled, with the same labels.
  if python_h5py "re-label of a scene with the old annotate keys"; then
    mkdir -p "$tmp/gen/oldkeys/scenes" && cp "$ds/dataset.json" "$tmp/gen/oldkeys/" &&
      cp "$scene" "$tmp/gen/oldkeys/scenes/"
    /usr/bin/python3 - "$tmp/gen/oldkeys/scenes/scene_000000.h5" <<'PY'
import sys, h5py
with h5py.File(sys.argv[1], "r+") as f:
    cfg = f.attrs["config"]
    cfg = cfg.decode() if isinstance(cfg, bytes) else cfg
    assert "  labelers: [suction, finger, region]\n" in cfg, cfg
    f.attrs["config"] = cfg.replace("  labelers: [suction, finger, region]\n", "  suction: true\n  finger: true\n")
PY
    expect_exit 0 "annotate of a scene with the old annotate.suction/finger keys" \
      "$ann" "$tmp/gen/oldkeys" --objects "$repo/samples/objects.yaml" --gripper "$repo/samples/gripper.yaml"
    expect_exit 0 "its labels are unchanged" "$bin/bingrasp-inspect" --diff "$scene" "$tmp/gen/oldkeys/scenes/scene_000000.h5"
  fi

  sed 's/views: 2/viewz: 2/' "$cfg" >"$tmp/gen/typo.yaml"
  expect_exit 2 "gen with a typo in the config" "$gen" --config "$tmp/gen/typo.yaml" --out "$tmp/gen/t"
  expect_in "viewz" "the typo is named"
  if [ ! -e "$tmp/gen/t/dataset.json" ]; then pass "bad config leaves no dataset"; else fail "bad config left a dataset"; fi
  expect_exit 2 "gen refuses a non-empty --out" "$gen" --config "$cfg" --out "$ds"
  expect_exit 2 "gen with a missing gripper file" \
    "$gen" --config "$cfg" --out "$tmp/gen/g" --gripper "$tmp/nope.yaml"
  unset BINGRASP_CACHE_DIR
}

# ------------------------------------------------- options: one CLI path, --set, --version (formats)
test_options() {
  local gen="$bin/bingrasp-gen" ann="$bin/bingrasp-annotate" cfg="$repo/tests/gen-small.yaml"
  local tool first
  for tool in gen annotate reproject inspect make-samples; do
    expect_exit 0 "$tool --version" "$bin/bingrasp-$tool" --version
    expect_in "bingrasp " "$tool --version names the version"
    expect_exit 2 "$tool with an unknown option" "$bin/bingrasp-$tool" --bogus
    expect_in "bingrasp-$tool: error: " "$tool: usage errors look the same in every tool"
    if [ "$(wc -l <<<"$out")" -eq 1 ]; then pass "$tool: a usage error is one line"; else fail "$tool: a usage error is one line" "$out"; fi
    expect_exit 0 "$tool --help" "$bin/bingrasp-$tool" --help
    expect_in "--set" "$tool --help lists --set"
  done
  expect_exit 2 "inspect --set has no keys to set" "$bin/bingrasp-inspect" --set a.b=1 "$tmp/x.h5"
  expect_in "--set a.b=1: unknown key" "inspect --set: the message names the override"

  export BINGRASP_CACHE_DIR="$tmp/opt/cache"
  # #16 item 11: seeds outside 0..2^64-1, negative jobs, empty configs, quoted numbers.
  expect_exit 2 "gen --seed -1" "$gen" --config "$cfg" --out "$tmp/opt/s1" --seed -1
  expect_in "dataset.seed" "gen --seed -1: the message names the key"
  expect_exit 2 "gen --seed 99999999999999999999999" "$gen" --config "$cfg" --out "$tmp/opt/s2" --seed 99999999999999999999999
  expect_exit 2 "gen --jobs -1" "$gen" --config "$cfg" --out "$tmp/opt/s3" --jobs -1
  expect_in "dataset.jobs" "gen --jobs -1: the message names the key"
  printf '# nothing but a comment\n' >"$tmp/opt-empty.yaml"
  expect_exit 2 "gen with a comment-only --config" "$gen" --config "$tmp/opt-empty.yaml" --out "$tmp/opt/s4"
  expect_in "opt-empty.yaml: the config is empty" "empty config: the message names the file"
  sed 's/views: 2/views: "2"/' "$cfg" >"$tmp/opt-quoted.yaml"
  expect_exit 2 "gen with a quoted number" "$gen" --config "$tmp/opt-quoted.yaml" --out "$tmp/opt/s5"
  expect_in "camera.views': expected an integer, got the quoted text" "quoted number: the message says why"
  expect_exit 2 "gen --set of an unknown key" "$gen" --config "$cfg" --out "$tmp/opt/s6" --set camera.viewz=1
  expect_in "--set camera.viewz=1: unknown key 'camera.viewz'" "gen --set: an unknown key is named"
  expect_exit 2 "gen --set of a bad value" "$gen" --config "$cfg" --out "$tmp/opt/s7" --set annotate.stride=0
  expect_in "--set annotate.stride=0: key 'annotate.stride'" "gen --set: a bad value is named"
  if [ ! -e "$tmp/opt/s7/dataset.json" ]; then pass "a bad --set leaves no dataset"; else fail "a bad --set left a dataset"; fi

  # The largest seed is recorded as itself; the resolved config, fed back, makes the same bytes.
  expect_exit 0 "gen --seed 18446744073709551615 --set annotate.stride=2" \
    "$gen" --config "$cfg" --out "$tmp/opt/a" --seed 18446744073709551615 --set annotate.stride=2 --set camera.views=1 --jobs 2
  first="$tmp/opt/a/scenes/scene_000000.h5"
  if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["config"], end="")' \
    "$tmp/opt/a/dataset.json" >"$tmp/opt-resolved.yaml"; then
    if grep -q '^  seed: 18446744073709551615$' "$tmp/opt-resolved.yaml" && grep -q '^  stride: 2$' "$tmp/opt-resolved.yaml"; then
      pass "the resolved config records the seed and the --set"
    else
      fail "the resolved config records the seed and the --set" "$(cat "$tmp/opt-resolved.yaml")"
    fi
    expect_exit 0 "gen from the resolved config" "$gen" --config "$tmp/opt-resolved.yaml" --out "$tmp/opt/b" --jobs 1
    if cmp -s "$first" "$tmp/opt/b/scenes/scene_000000.h5"; then pass "the resolved config gives byte-identical scene files"; else fail "the resolved config gave other bytes"; fi
  else
    fail "python3 is needed to read dataset.json here (json module of the standard library)"
  fi
  # bingrasp-annotate records what made its labels: config and labels/ attributes.
  expect_exit 0 "annotate --stride 1 with the 15 mm cup" "$ann" "$tmp/opt/b" --stride 1 --gripper "$repo/samples/gripper-15mm-cup.yaml"
  expect_exit 0 "inspect the re-labelled scene" "$bin/bingrasp-inspect" "$tmp/opt/b/scenes/scene_000000.h5"
  expect_in "    stride: 1" "annotate --stride is recorded in the scene's config"
  if python_h5py "labels/ provenance attributes"; then
    if /usr/bin/python3 - "$tmp/opt/b/scenes/scene_000000.h5" <<'PY'
import sys, hashlib, h5py
f = h5py.File(sys.argv[1], "r")
a = f["views/000/labels"].attrs
g = a["gripper"]
g = g.decode() if isinstance(g, bytes) else g
assert "name: rec-gripper-15mm-cup" in g, g
assert "cup_radius_m: 0.015" in g
assert a["gripper_sha256"] == hashlib.sha256(g.encode()).hexdigest()
ann = a["annotate"]
assert "stride: 1" in (ann.decode() if isinstance(ann, bytes) else ann)
PY
    then pass "labels/ records the gripper (YAML + sha256) and the annotate options"; else fail "labels/ provenance attributes"; fi
  else
    echo "skip labels/ attribute check: python3 with h5py and numpy not found"
  fi
  expect_exit 2 "annotate --set of a key it does not take" "$ann" "$tmp/opt/b" --set camera.views=3
  expect_in "--set camera.views=3: unknown key" "annotate --set: a foreign key is named"
  expect_exit 2 "annotate --set gripper key out of range" "$ann" "$tmp/opt/b" --set gripper.suction.ring_points=3
  expect_in "--set gripper.suction.ring_points=3" "annotate --set gripper.*: the override is named"
  unset BINGRASP_CACHE_DIR
}

test_inspect
test_reproject
test_gen_annotate
test_options

finish
