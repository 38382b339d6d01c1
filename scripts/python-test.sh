#!/usr/bin/env bash
# Installs the Python package from python/ exactly as the README says (`pip install ./python`:
# pip's isolated build, which fetches maturin itself as pyproject.toml's build-system asks, as
# on a fresh clone) and runs its pytest suite against the CLI. Idempotent: installs numpy,
# pandas and pytest only when missing, and removes an installed railrough first so that the
# package tested is the one just built from the current source.
#
#   scripts/python-test.sh [pytest arguments]
#
# PYTHON chooses the interpreter (default python3); RAILROUGH_CLI the CLI the tests compare
# against (default target/release/railrough, built here if missing or stale).
set -euo pipefail
cd "$(dirname "$0")/.."

python="${PYTHON:-python3}"

missing=()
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

# The README's install command, unchanged: no --no-build-isolation (which would use a maturin
# installed here instead of the one pyproject.toml names) and no `maturin develop` shortcut.
"$python" -m pip uninstall --quiet --yes railrough >/dev/null 2>&1 || true
"$python" -m pip install ./python

# Run from the tests folder so that `import railrough` is the installed package, not the
# source folder python/railrough (which has no compiled module).
cd python/tests
# The Spark tests need pyspark and a Java runtime: scripts/spark-test.sh runs them.
exec "$python" -m pytest -q -p no:cacheprovider --ignore-glob="test_spark*" "$@"
