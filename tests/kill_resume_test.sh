#!/usr/bin/env bash
# kill -9 at random moments: 10 kills of a 20-scene run, each followed by --resume. After
# every kill each scene file present is whole (byte-identical to an uninterrupted run's);
# the final resumed run leaves no temporary file and equals the uninterrupted run.
#   bash tests/kill_resume_test.sh BIN_DIR [SEED]   (from the repository root; ctest does this)
set -euo pipefail

bin=${1:?usage: bash tests/kill_resume_test.sh BIN_DIR [SEED]}
bin=$(cd "$bin" && pwd)
seed=${2:-$(( $(date +%s) % 100000 ))}
RANDOM=$seed
echo "kill_resume_test: random seed $seed (rerun with: bash tests/kill_resume_test.sh BIN_DIR $seed)"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bingrasp-kill-test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { failures=$((failures + 1)); echo "FAIL $1"; }
gen() { "$bin/bingrasp-gen" --config tests/batch-tiny.yaml --scenes 20 --jobs 2 --quiet "$@"; }

gen --out "$tmp/ref"
killed="$tmp/killed"
for k in $(seq 1 10); do
  gen --out "$killed" --resume 2>/dev/null &
  pid=$!
  # 0.2 ... 2.5 s: from start-up (loading, locks, dataset.json) to mid-write of scenes.
  delay=$(( 200 + RANDOM % 2300 ))
  sleep "$(printf '%d.%03d' $((delay / 1000)) $((delay % 1000)))"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  n=0
  for f in "$killed"/scenes/scene_*.h5; do
    [ -e "$f" ] || continue
    n=$((n + 1))
    cmp -s "$f" "$tmp/ref/scenes/$(basename "$f")" || fail "kill $k (after ${delay} ms): $(basename "$f") is not whole"
  done
  echo "kill $k after ${delay} ms: $n whole scene files"
done
gen --out "$killed" --resume
left=$(find "$killed" -name '*.tmp-*' | wc -l)
[ "$left" -eq 0 ] || fail "$left temporary file(s) survived the resumed run: $(find "$killed" -name '*.tmp-*' | head -3)"
for f in "$tmp"/ref/scenes/scene_*.h5; do
  cmp -s "$f" "$killed/scenes/$(basename "$f")" || fail "$(basename "$f") differs from the uninterrupted run"
done
[ "$(ls "$killed/scenes" | grep -c '\.h5$')" -eq 20 ] || fail "the resumed folder does not hold 20 scenes"
cmp -s "$tmp/ref/dataset.json" "$killed/dataset.json" || fail "dataset.json differs from the uninterrupted run's"
if [ "$failures" -eq 0 ]; then echo "kill_resume_test: ok"; else echo "kill_resume_test: $failures failure(s)"; exit 1; fi
