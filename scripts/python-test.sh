#!/usr/bin/env bash
# Builds and installs the Python package from python/ and runs its pytest suite against the
# CLI. Idempotent: installs maturin, numpy, pandas and pytest only when missing, then
# reinstalls the package from the current source (pip install ./python).
#
#   scripts/python-test.sh [pytest arguments]
#
# PYTHON chooses the interpreter (default python3); RAILROUGH_CLI the CLI the tests compare
# against (default target/release/railrough, built here if missing or stale).
set -euo pipefail
cd "$(dirname "$0")/.."

python="${PYTHON:-python3}"

missing=()
"$python" -c "import maturin" >/dev/null 2>&1 || missing+=("maturin>=1.5,<2")
"$python" -c "import numpy" >/dev/null 2>&1 || missing+=("numpy")
"$python" -c "import pandas" >/dev/null 2>&1 || missing+=("pandas")
"$python" -c "import pytest" >/dev/null 2>&1 || missing+=("pytest")
if [ "${#missing[@]}" -gt 0 ]; then
  echo "installing ${missing[*]}"
  "$python" -m pip install --quiet "${missing[@]}"
fi

if [ -z "${RAILROUGH_CLI:-}" ]; then
  cargo build --release -p railrough-cli
  export RAILROUGH_CLI="$PWD/target/release/railrough"
fi

# The build backend is the maturin just checked for (no isolated build environment to
# download); --force-reinstall so that the current source is what gets tested.
"$python" -m pip install --quiet --no-build-isolation --no-deps --force-reinstall ./python

# Run from the tests folder so that `import railrough` is the installed package, not the
# source folder python/railrough (which has no compiled module).
cd python/tests
# The Spark tests need pyspark and a Java runtime: scripts/spark-test.sh runs them.
exec "$python" -m pytest -q -p no:cacheprovider --ignore-glob="test_spark*" "$@"
