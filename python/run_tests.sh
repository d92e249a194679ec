#!/usr/bin/env bash
# Runs the Python tests (python/tests: the package, the PyTorch dataset, bingrasp-inspect's
# --preview/--diff and the exporters' independent readers) with Debian's interpreter and
# pytest. Registered with ctest.
#   python/run_tests.sh BIN_DIR [PYTEST_ARGS...]
# Exit codes: pytest's, except that "no tests collected" (pytest's 5) and a missing
# interpreter or module are failures too, each with a message saying what is missing.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin_dir=${1:?usage: run_tests.sh BIN_DIR [PYTEST_ARGS...]}
shift
py=${BINGRASP_PYTHON:-/usr/bin/python3}
if [ ! -x "$py" ]; then
  echo "run_tests.sh: $py not found (Debian's python3; run scripts/setup-deps)" >&2
  exit 1
fi
for m in h5py numpy torch pytest PIL; do
  if ! "$py" -c "import $m" 2>/dev/null; then
    echo "run_tests.sh: $py cannot import '$m' (run scripts/setup-deps)" >&2
    exit 1
  fi
done
dirs=("$here/tests")
export BINGRASP_BIN_DIR=$bin_dir
export PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
export PYTHONDONTWRITEBYTECODE=1
"$py" -m pytest -q -p no:cacheprovider "${dirs[@]}" "$@"
rc=$?
case $rc in
  0) ;;
  5) echo "run_tests.sh: pytest collected no tests in ${dirs[*]}: that is a failure" >&2; rc=1 ;;
  *) echo "run_tests.sh: pytest exited $rc" >&2 ;;
esac
exit $rc
