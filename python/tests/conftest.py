"""Shared fixtures: the repository, the `kirchhoff` binary to compare with, free ports."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def kirchhoff_binary() -> Path:
    """The CLI the Python results are compared with: $KIRCHHOFF_BIN, else the newest of
    this checkout's builds (`cargo test` builds target/debug/kirchhoff)."""
    env = os.environ.get("KIRCHHOFF_BIN")
    if env:
        return Path(env)
    built = [ROOT / "target" / profile / "kirchhoff" for profile in ("release", "debug")]
    built = [p for p in built if p.exists()]
    if built:
        return max(built, key=lambda p: p.stat().st_mtime)
    found = shutil.which("kirchhoff")
    if found:
        return Path(found)
    pytest.fail("no kirchhoff binary: build it (cargo build --release) or set KIRCHHOFF_BIN")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Run the CLI from the repository root; returns the CompletedProcess (text)."""
    binary = kirchhoff_binary()

    def run(*args, check=True):
        r = subprocess.run(
            [str(binary), *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=600
        )
        if check and r.returncode != 0:
            raise AssertionError(f"kirchhoff {' '.join(map(str, args))} exited {r.returncode}:\n{r.stderr}")
        return r

    return run
