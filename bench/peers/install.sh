#!/bin/sh
# Installs the peer tools of the line-chain benchmark (bench/peers/*.py):
# SciPy + NumPy and CasADi from PyPI into the user site, and GNU Octave
# (ode15s) through apt-get when it is available and quick to get.
# Usage: sh bench/peers/install.sh [--octave]
set -e
PY=${PYTHON:-python3}
"$PY" -m pip install --user --quiet numpy scipy casadi
"$PY" -c "import numpy, scipy, casadi; print('numpy', numpy.__version__, 'scipy', scipy.__version__, 'casadi', casadi.__version__)"
if [ "$1" = "--octave" ]; then
    if command -v octave >/dev/null 2>&1; then
        echo "octave already installed"
    elif command -v apt-get >/dev/null 2>&1; then
        # octave-cli without the GUI and docs; several hundred MB
        apt-get install -y --no-install-recommends octave >/dev/null && octave --version | head -1
    else
        echo "no apt-get: Octave skipped"
    fi
fi
