#!/usr/bin/env bash
# The project's test command (README): the Rust tests, then the Python package's.
#
#   tools/test-all.sh            everything
#   tools/test-all.sh --python   only the Python part (wheel build + pytest)
#
# The Python part makes a virtual environment in .venv (git-ignored), installs the pinned
# test requirements (python/requirements-test.txt, then python/requirements-extra.txt when
# it exists — the place for further test dependencies such as browser tests), builds the
# wheel with maturin and installs it, and runs pytest over python/tests and tests/py.
# pytest's exit status 5 ("no tests collected") counts as a failure.
set -euo pipefail
cd "$(dirname "$0")/.."

python_only=false
[[ "${1:-}" == "--python" ]] && python_only=true

if ! $python_only; then
  cargo test --workspace
fi
# python/tests compare the package's results with the CLI's: the debug build of this
# checkout (`cargo test` has built it already; a no-op then)
cargo build --quiet --bin kirchhoff
export KIRCHHOFF_BIN="$PWD/target/debug/kirchhoff"
# python/tests/test_fmu.py packs the FMU library into its FMUs: the release cdylib
# (docs/fmi.md; `kirchhoff fmu` finds it as ../release/libkirchhoff_fmu.so from the debug binary)
cargo build --quiet --release -p kirchhoff-fmu
export KIRCHHOFF_FMU_LIB="$PWD/target/release/libkirchhoff_fmu.so"

PYTHON="${PYTHON:-python3}"
if [[ ! -x .venv/bin/python ]]; then
  "$PYTHON" -m venv .venv
fi
VPY=.venv/bin/python
"$VPY" -m pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
if [[ -f python/requirements-extra.txt ]]; then
  "$VPY" -m pip install --quiet --disable-pip-version-check -r python/requirements-extra.txt
fi

# the wheel shares the workspace's target directory, so the Rust crates built above are reused
export CARGO_TARGET_DIR="$PWD/target"
rm -rf target/wheels
"$VPY" -m maturin build --release --manifest-path python/Cargo.toml --out target/wheels --quiet
"$VPY" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps target/wheels/kirchhoff-*.whl

folders=(python/tests)
[[ -d tests/py ]] && folders+=(tests/py)
set +e
# run from outside the source tree, so that the installed wheel is what is imported
(cd target && "../$VPY" -m pytest -q -p no:cacheprovider --rootdir=.. "${folders[@]/#/../}")
status=$?
set -e
if [[ $status -eq 5 ]]; then
  echo "error: pytest collected no tests" >&2
  exit 1
fi
exit $status
