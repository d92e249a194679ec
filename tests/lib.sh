# Helpers shared by the shell end-to-end tests (cli_test.sh, reliability_test.sh,
# batch_test.sh). Source it after `set -euo pipefail`; it sets passed/failed/out, makes
# $tmp (removed at exit; TEST_NAME names it) and ends with `finish`:
#   expect_exit CODE NAME CMD...  runs CMD, stdout+stderr into $out; passes if it exits CODE
#   expect_in TEXT NAME / expect_not_in TEXT NAME   on the last command's output
#   expect_no_temporaries DIR NAME  no *.tmp-* file or staging folder left under DIR
#   python_h5py NAME              true if /usr/bin/python3 has h5py and numpy (see below)
#   finish                        prints the tally; exit status 0 only if nothing failed
passed=0
failed=0
out=""
tmp=$(mktemp -d "${TMPDIR:-/tmp}/bingrasp-${TEST_NAME:-test}.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

pass() { passed=$((passed + 1)); echo "ok   $1"; }
fail() { failed=$((failed + 1)); echo "FAIL $1"; [ -n "${2:-}" ] && echo "$2" | sed 's/^/     | /' | head -20; }

expect_exit() {
  local want=$1 name=$2 rc=0
  shift 2
  out=$("$@" 2>&1) || rc=$?
  if [ "$rc" -eq "$want" ]; then pass "$name (exit $rc)"; else fail "$name: exit $rc, expected $want" "$out"; fi
}
expect_in() { if grep -qF -- "$1" <<<"$out"; then pass "$2"; else fail "$2: output lacks '$1'" "$out"; fi; }
expect_not_in() { if grep -qF -- "$1" <<<"$out"; then fail "$2: output has '$1'" "$out"; else pass "$2"; fi; }
expect_no_temporaries() {
  local left
  left=$(find "$1" -name '*.tmp-*' | head -5)
  if [ -z "$left" ]; then pass "$2"; else fail "$2: temporary files left" "$left"; fi
}

# Without h5py the check NAME fails (scripts/setup-deps installs it), unless
# BINGRASP_ALLOW_NO_H5PY=1 says to skip it: a check that cannot run never vanishes silently.
python_h5py() {
  if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c 'import h5py, numpy' 2>/dev/null; then
    return 0
  fi
  if [ "${BINGRASP_ALLOW_NO_H5PY:-0}" = 1 ]; then
    echo "skip $1: /usr/bin/python3 with h5py and numpy not installed"
  else
    fail "$1: /usr/bin/python3 lacks h5py/numpy (scripts/setup-deps; BINGRASP_ALLOW_NO_H5PY=1 skips)"
  fi
  return 1
}

finish() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
