#!/usr/bin/env bash
# The project's test command (README): the Rust tests, then the Python tests (tests/py: the
# report's browser test in Debian's chromium, driven by playwright).
#
# The Python part makes a virtual environment in .venv (git-ignored), installs the test
# requirements (tests/py/requirements.txt) and runs pytest over tests/py. pytest's exit
# status 5 ("no tests collected") counts as a failure.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --workspace

PYTHON="${PYTHON:-python3}"
if [[ ! -x .venv/bin/python ]]; then
  "$PYTHON" -m venv .venv
fi
VPY=.venv/bin/python
"$VPY" -m pip install --quiet --disable-pip-version-check -r tests/py/requirements.txt

set +e
"$VPY" -m pytest -q -p no:cacheprovider tests/py
status=$?
set -e
if [[ $status -eq 5 ]]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit $status
