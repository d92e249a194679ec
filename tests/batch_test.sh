#!/usr/bin/env bash
# Batch runs of bingrasp-gen into shared folders: scene i is byte-identical from a full
# run, shards, ranges, overlapping and resumed runs; locks keep concurrent runs apart;
# dataset.json is rebuilt from the scene files; splits are deterministic.
#   bash tests/batch_test.sh BIN_DIR        (run from the repository root; ctest does this)
set -euo pipefail

bin=${1:?usage: bash tests/batch_test.sh BIN_DIR}
bin=$(cd "$bin" && pwd)
repo_root=$(pwd)
TEST_NAME=batch-test
source "$(dirname "$0")/lib.sh"
same_scenes() {
  local a b diffs
  a=$(cd "$2/scenes" && ls scene_*.h5 2>/dev/null | tr '\n' ' ')
  b=$(cd "$3/scenes" && ls scene_*.h5 2>/dev/null | tr '\n' ' ')
  if [ "$a" != "$b" ]; then fail "$1: scene files differ: [$a] vs [$b]"; return; fi
  diffs=""
  for f in $a; do cmp -s "$2/scenes/$f" "$3/scenes/$f" || diffs="$diffs $f"; done
  if [ -z "$diffs" ]; then pass "$1"; else fail "$1: bytes differ:$diffs"; fi
}
gen() { "$bin/bingrasp-gen" --config tests/batch-tiny.yaml "$@"; }
json() { /usr/bin/python3 -c "import json,sys; d=json.load(open('$1/dataset.json')); print($2)"; }

# The reference: one plain run of scenes 0..5.
expect_exit 0 "a plain run of 6 scenes" gen --out "$tmp/full" --scenes 6 --jobs 2
ref="$tmp/full"

# Scenes carry no run-level keys and no folder-dependent paths.
if /usr/bin/python3 -c 'import h5py' 2>/dev/null; then
  cfg=$(/usr/bin/python3 -c "import h5py; f=h5py.File('$ref/scenes/scene_000003.h5'); print(f.attrs['config']); print('MANIFEST', f.attrs['manifest'], f.attrs['manifest_sha256'])")
  if grep -qE '^\s*(scenes|first_scene|jobs|cache_dir):' <<<"$cfg"; then fail "scene config holds run-level keys" "$cfg"; else pass "scene config holds no run-level keys"; fi
  if grep -qE '^MANIFEST objects.yaml [0-9a-f]{64}$' <<<"$cfg"; then pass "scene records the manifest by name and sha256"; else fail "scene manifest attrs" "$(grep MANIFEST <<<"$cfg")"; fi
fi

# Two shards in parallel into one folder; two ranges in parallel into another.
gen --jobs 1 --out "$tmp/shards" --scenes 0:6 --shard 0/2 --quiet & p1=$!
gen --jobs 1 --out "$tmp/shards" --scenes 0:6 --shard 1/2 --quiet & p2=$!
rc1=0; rc2=0; wait $p1 || rc1=$?; wait $p2 || rc2=$?
[ "$rc1$rc2" = "00" ] && pass "two concurrent shards into one folder both succeed" || fail "concurrent shards: exits $rc1 $rc2"
same_scenes "shards 0/2 + 1/2 = the full run" "$ref" "$tmp/shards"
cmp -s "$ref/dataset.json" "$tmp/shards/dataset.json" && pass "shards: dataset.json identical to the full run's" || fail "shards: dataset.json differs" "$(diff "$ref/dataset.json" "$tmp/shards/dataset.json" | head)"

gen --jobs 1 --out "$tmp/ranges" --scenes 0:3 --quiet & p1=$!
gen --jobs 1 --out "$tmp/ranges" --scenes 3:6 --quiet & p2=$!
rc1=0; rc2=0; wait $p1 || rc1=$?; wait $p2 || rc2=$?
[ "$rc1$rc2" = "00" ] && pass "two concurrent disjoint ranges both succeed" || fail "disjoint ranges: exits $rc1 $rc2"
same_scenes "ranges 0:3 + 3:6 = the full run" "$ref" "$tmp/ranges"

# Overlapping ranges at once: nothing corrupt, nothing made twice.
gen --jobs 1 --out "$tmp/overlap" --scenes 0:5 --log-file "$tmp/overlap1.log" --quiet & p1=$!
gen --jobs 1 --out "$tmp/overlap" --scenes 1:6 --log-file "$tmp/overlap2.log" --quiet & p2=$!
rc1=0; rc2=0; wait $p1 || rc1=$?; wait $p2 || rc2=$?
[ "$rc1$rc2" = "00" ] && pass "two overlapping ranges both succeed" || fail "overlapping ranges: exits $rc1 $rc2"
same_scenes "overlapping ranges = the full run" "$ref" "$tmp/overlap"
made=$(cat "$tmp/overlap1.log" "$tmp/overlap2.log" | grep -cE '^bingrasp-gen: scene [0-9]+:' || true)
[ "$made" -eq 6 ] && pass "overlapping ranges made each scene once" || fail "overlapping ranges made $made scenes (expected 6)" "$(cat "$tmp"/overlap*.log)"

# Two plain runs into one folder at once: one succeeds, the other refuses clearly.
gen --jobs 1 --out "$tmp/two" --scenes 3 --quiet 2>"$tmp/two1.err" & p1=$!
gen --jobs 1 --out "$tmp/two" --scenes 3 --quiet 2>"$tmp/two2.err" & p2=$!
rc1=0; rc2=0; wait $p1 || rc1=$?; wait $p2 || rc2=$?
if [ "$((rc1 + rc2))" -eq 2 ] && [ "$((rc1 * rc2))" -eq 0 ]; then pass "two plain runs into one folder: one exits 0, one exits 2"; else fail "two plain runs: exits $rc1 $rc2" "$(cat "$tmp"/two*.err)"; fi
grep -q "exists and is not empty" "$tmp/two1.err" "$tmp/two2.err" && pass "the refused run says why" || fail "refused run's message" "$(cat "$tmp"/two*.err)"

# --resume: remakes what is missing, skips the rest, removes dead runs' temporaries only.
cp -r "$ref" "$tmp/resume"
rm "$tmp/resume/scenes/scene_000002.h5"
host=$(hostname -s)
: >"$tmp/resume/scenes/scene_000002.h5.tmp-999999-0@$host"   # dead pid on this host
: >"$tmp/resume/scenes/scene_000005.h5.tmp-$$-0@$host"       # a live process (this shell)
: >"$tmp/resume/scenes/scene_000004.h5.tmp-1-0@otherhost"    # another host, scene not ours
expect_exit 2 "a plain run into a finished folder is refused" gen --out "$tmp/resume" --scenes 6
expect_in "--resume" "the refusal suggests --resume"
expect_exit 0 "--resume finishes the folder" gen --out "$tmp/resume" --scenes 0:4 --resume
expect_in "made 1 scenes" "--resume made only the missing scene"
expect_in "skipped 3 already made" "--resume skipped the finished scenes"
same_scenes "resumed folder = the full run" "$ref" "$tmp/resume"
[ ! -e "$tmp/resume/scenes/scene_000002.h5.tmp-999999-0@$host" ] && pass "--resume removed a dead run's temporary" || fail "dead temporary survived"
[ -e "$tmp/resume/scenes/scene_000005.h5.tmp-$$-0@$host" ] && pass "--resume kept a live run's temporary" || fail "live temporary removed"
[ -e "$tmp/resume/scenes/scene_000004.h5.tmp-1-0@otherhost" ] && pass "--resume kept another host's temporary of a scene it did not lock" || fail "other host's temporary removed"
rm -f "$tmp/resume/scenes/"*.tmp-*
expect_exit 2 "--resume with another seed is refused" gen --out "$tmp/resume" --scenes 6 --resume --seed 8
expect_in "holds another dataset: seed 7" "the refusal names the seed"
expect_exit 2 "--scenes A:B with another config is refused" "$bin/bingrasp-gen" --config tests/gen-small.yaml --out "$tmp/resume" --scenes 6:7
expect_in "config differs" "the refusal says the config differs"

# bingrasp-dataset merge: rebuilt from the files; a missing scene is listed, not hidden.
cp -r "$ref" "$tmp/merge"
expect_exit 0 "merge of a complete dataset" "$bin/bingrasp-dataset" merge "$tmp/merge"
cmp -s "$ref/dataset.json" "$tmp/merge/dataset.json" && pass "merge reproduces gen's dataset.json" || fail "merge changed dataset.json" "$(diff "$ref/dataset.json" "$tmp/merge/dataset.json" | head)"
rm "$tmp/merge/scenes/scene_000004.h5"
expect_exit 0 "merge with a scene missing" "$bin/bingrasp-dataset" merge "$tmp/merge"
expect_in "1 planned scene(s) missing" "merge reports the missing scene"
[ "$(json "$tmp/merge" "d['missing_scenes'], d['num_scenes'], d['complete']")" = "[4] 5 False" ] && pass "dataset.json lists the missing index" || fail "dataset.json after merge" "$(json "$tmp/merge" "d['missing_scenes'], d['num_scenes'], d['complete']")"
expect_exit 2 "merge --require-complete of an incomplete dataset" "$bin/bingrasp-dataset" merge "$tmp/merge" --require-complete
cp "$tmp/resume/scenes/scene_000000.h5" "$tmp/merge/scenes/scene_000009.h5"
expect_exit 2 "merge refuses a scene whose index disagrees with its name" "$bin/bingrasp-dataset" merge "$tmp/merge"

# bingrasp-dataset split: deterministic, by scene or by held-out objects.
cp -r "$ref" "$tmp/split"
expect_exit 0 "split by scene" "$bin/bingrasp-dataset" split "$tmp/split" --val 0.2 --test 0.2 --seed 3
s1=$(json "$tmp/split" "d['splits']")
"$bin/bingrasp-dataset" split "$tmp/split" --val 0.2 --test 0.2 --seed 3 >/dev/null
[ "$s1" = "$(json "$tmp/split" "d['splits']")" ] && pass "split is deterministic" || fail "split differs between runs"
[ "$(json "$tmp/split" "len(d['splits']['train']), len(d['splits']['val']), len(d['splits']['test'])")" = "4 1 1" ] && pass "split sizes 4/1/1 of 6" || fail "split sizes" "$s1"
expect_exit 0 "split with held-out objects" "$bin/bingrasp-dataset" split "$tmp/split" --val 0 --test 0.3 --seed 1 --held-out-objects
check=$(/usr/bin/python3 - "$tmp/split" <<'PY' 2>&1 || true
import json, sys, h5py
d = json.load(open(sys.argv[1] + "/dataset.json")); s = d["splits"]
test_objects = set(d["split_options"]["objects"]["test"])
assert s["train"] and s["test"], s
for i in s["train"]:
    with h5py.File("%s/scenes/scene_%06d.h5" % (sys.argv[1], i)) as f:
        names = {n.decode() if isinstance(n, bytes) else n for n in f["objects/name"][()]}
    assert not names & test_objects, (i, names & test_objects)
print("disjoint", len(s["train"]), len(s["test"]))
PY
)
grep -q "^disjoint" <<<"$check" && pass "train scenes never hold a held-out object ($check)" || fail "held-out objects leak into train" "$check"
"$bin/bingrasp-dataset" merge "$tmp/split" >/dev/null
json "$tmp/split" "d['split_options']['mode']" | grep -q held_out_objects && pass "merge keeps the split" || fail "merge dropped the split"

# Logs: one plain line per scene when stderr is not a terminal; --quiet; --log-file.
expect_exit 0 "a run with stderr to a file" gen --out "$tmp/log" --scenes 2 --log-file "$tmp/log.txt"
expect_in "bingrasp-gen: scene 1: 3 objects, settled" "one line per finished scene"
expect_in "ETA" "the line gives an ETA"
grep -q "scene 0:" "$tmp/log.txt" && pass "--log-file gets the lines" || fail "--log-file" "$(cat "$tmp/log.txt")"
# The heaviest scenes start first: one worker finishes them in order of falling object count.
expect_exit 0 "a run of scenes with 1 to 6 objects" gen --out "$tmp/order" --scenes 6 --jobs 1 --set "objects.count=[1, 6]" --log-file "$tmp/order.log" --quiet
counts=$(grep -oE 'scene [0-9]+: [0-9]+ objects' "$tmp/order.log" | awk '{print $3}' | tr '\n' ' ')
falling=$(tr ' ' '\n' <<<"$counts" | grep . | sort -rn | tr '\n' ' ')
kinds=$(tr ' ' '\n' <<<"$counts" | grep . | sort -u | wc -l)
[ "$counts" = "$falling" ] && [ "$kinds" -gt 2 ] && pass "scenes made heaviest first (objects: $counts)" || fail "scene order by object count: $counts" "$(cat "$tmp/order.log")"
expect_exit 0 "--quiet" gen --out "$tmp/quiet" --scenes 1 --quiet
[ -z "$out" ] && pass "--quiet prints nothing" || fail "--quiet printed" "$out"

# --dry-run: validates, prints the plan and an estimate, writes nothing.
expect_exit 0 "--dry-run" gen --out "$tmp/dry" --scenes 0:100 --shard 1/4 --dry-run
expect_in "25 scenes, 25 views" "--dry-run counts the scenes and views of the shard"
expect_in "# estimate:" "--dry-run gives a time and disk estimate"
expect_in "seed: 7" "--dry-run prints the resolved config"
[ ! -e "$tmp/dry" ] && pass "--dry-run writes nothing" || fail "--dry-run created --out"
expect_exit 2 "--scenes with a reversed range" gen --out "$tmp/bad" --scenes 5:2
expect_exit 2 "--shard out of range" gen --out "$tmp/bad" --shard 4/4
expect_exit 2 "--scenes not a number" gen --out "$tmp/bad" --scenes x

# Re-labelling at scale: sidecar label sets (scene files untouched), by range, equal to an
# in-place re-label; inspect and the Python loader read them.
ann() { "$bin/bingrasp-annotate" "$@"; }
cup15="$repo_root/samples/gripper-15mm-cup.yaml"
cp -r "$ref" "$tmp/inplace"
expect_exit 0 "annotate in place with the 15 mm cup" ann "$tmp/inplace" --gripper "$cup15" --jobs 2
scene_sums=$(cd "$ref/scenes" && sha256sum scene_*.h5)
expect_exit 0 "annotate --out, scenes 0:3" ann "$ref" --out "$ref/labels/cup15" --scenes 0:3 --gripper "$cup15" --jobs 2
expect_in "3 scenes" "the first run labels 3 scenes"
expect_exit 0 "annotate --out, scenes 3:6 into the same label set" ann "$ref" --out "$ref/labels/cup15" --scenes 3:6 --gripper "$cup15" --jobs 2
if [ "$scene_sums" = "$(cd "$ref/scenes" && sha256sum scene_*.h5)" ]; then pass "sidecar runs leave the scene files untouched"; else fail "annotate --out changed scene files"; fi
n=$(ls "$ref/labels/cup15" | grep -c '^scene_[0-9]\{6\}\.labels\.h5$' || true)
if [ "$n" -eq 6 ]; then pass "six sidecar files"; else fail "expected 6 sidecars, found $n" "$(ls "$ref/labels/cup15")"; fi
side_kb=$(du -ck "$ref/labels/cup15"/*.h5 | tail -n 1 | cut -f1)
scene_kb=$(du -ck "$ref/scenes"/*.h5 | tail -n 1 | cut -f1)
if [ "$side_kb" -lt "$scene_kb" ]; then pass "a label set costs its labels ($side_kb KiB vs $scene_kb KiB of scenes)"; else fail "sidecars as big as the scenes ($side_kb vs $scene_kb KiB)"; fi
if out=$(PYTHONPATH="$repo_root/python" /usr/bin/python3 - "$ref" "$tmp/inplace" 2>&1 <<'PY'
import sys, numpy as np, bingrasp
side = bingrasp.Dataset(sys.argv[1], labels="cup15")
inplace = bingrasp.Dataset(sys.argv[2])
default = bingrasp.Dataset(sys.argv[1])
assert "cup15" in default.label_sets(), default.label_sets()
changed = 0
for a, b, c in zip(side.views, inplace.views, default.views):
    la, lb, lc = a.labels, b.labels, c.labels
    assert sorted(la) == sorted(lb), (sorted(la), sorted(lb))
    for k in la:
        assert np.array_equal(la[k], lb[k]), k + ": sidecar label differs from the in-place one"
    changed += int((la["suction"] != lc["suction"]).sum())
assert changed > 0, "the 15 mm cup label set equals the default labels"
print(len(side.views), "views equal to in place;", changed, "suction pixels differ from default")
PY
); then pass "Python: sidecar labels == in-place labels ($out)"; else fail "Python reading the sidecar label set" "$out"; fi
expect_exit 0 "inspect --preview with the sidecar label set" "$bin/bingrasp-inspect" "$ref" --preview "$tmp/prev" --labels "$ref/labels/cup15"
expect_exit 2 "annotate --out on a scene range with no scenes" ann "$ref" --out "$tmp/x" --scenes 50:60 --gripper "$cup15"
expect_in "no scene files in --scenes 50:60" "the empty range is named"

# inspect --verify: the assets on disk are still the ones that made the dataset.
cp -r "$repo_root/samples" "$tmp/assets"
expect_exit 0 "a 2-scene run from a copy of the samples" gen --out "$tmp/ver" --scenes 2 --objects "$tmp/assets/objects.yaml" --jobs 2
expect_exit 0 "inspect --verify of the fresh dataset" "$bin/bingrasp-inspect" --verify "$tmp/ver"
expect_in "is whole: 2 scenes" "verify says the dataset is whole"
mesh=$(/usr/bin/python3 -c "import h5py; f=h5py.File('$tmp/ver/scenes/scene_000000.h5'); print(f['objects/mesh_path'][0].decode())")
mesh_file=$(find "$tmp/assets/meshes" -name "$(basename "$mesh")" | head -n 1)
printf '\n' >>"$mesh_file"
expect_exit 1 "inspect --verify after a mesh changed" "$bin/bingrasp-inspect" --verify "$tmp/ver"
expect_in "PROBLEM mesh $mesh_file: changed" "verify names the changed mesh"
rm "$tmp/ver/scenes/scene_000001.h5"
expect_exit 1 "inspect --verify after a scene file was deleted" "$bin/bingrasp-inspect" --verify "$tmp/ver" --json
expect_in "scene_000001.h5" "verify names the missing scene file"
expect_exit 2 "inspect --verify of a folder without dataset.json" "$bin/bingrasp-inspect" --verify "$tmp/assets"

finish
