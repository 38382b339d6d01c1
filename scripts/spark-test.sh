#!/usr/bin/env bash
# The Spark job's tests (python/tests/test_spark*.py: Spark in local mode, local[2]) with
# their install steps. Idempotent: each step runs only when its result is missing.
#   - a Java runtime from Debian's packages (default-jre-headless) when `java` is absent;
#   - pyspark and pyarrow (and duckdb and pytest, to read the output back and run the tests) from PyPI
#     when absent;
#   - the railrough Python package from ./python when it is not installed or its Python
#     files differ from the repository's (RAILROUGH_REINSTALL=1 forces it);
#   - the release CLI, which the tests compare the job with.
# Used by .ci/run; works from any folder. PYTHON chooses the interpreter (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
python="${PYTHON:-python3}"
start=$SECONDS

if ! command -v java >/dev/null 2>&1; then
    echo "== installing a Java runtime (Debian package default-jre-headless)"
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    # Slim Debian images lack this folder, which the JRE's post-install step writes into.
    $sudo mkdir -p /usr/share/man/man1
    $sudo apt-get update -qq
    $sudo apt-get install -y -qq --no-install-recommends default-jre-headless >/dev/null
fi
java -version 2>&1 | head -n 1

need=()
"$python" -c "import pyspark" 2>/dev/null || need+=("pyspark>=4.0,<5")
# pyspark does not bring pyarrow, which applyInPandas needs (the package's `spark` extra does).
"$python" -c "import pyarrow" 2>/dev/null || need+=("pyarrow>=11")
"$python" -c "import duckdb" 2>/dev/null || need+=("duckdb")
"$python" -c "import pytest" 2>/dev/null || need+=("pytest")
if [ ${#need[@]} -gt 0 ]; then
    echo "== installing from PyPI: ${need[*]}"
    "$python" -m pip install --quiet "${need[@]}"
fi

# The installed package must be this repository's (the job and its tests import it).
current=$("$python" - <<'PY' 2>/dev/null || echo no
import filecmp, pathlib, railrough
inst = pathlib.Path(railrough.__file__).parent
src = pathlib.Path("python/railrough")
same = all(filecmp.cmp(p, inst / p.name, shallow=False) for p in src.glob("*.py") if (inst / p.name).exists()) \
    and all((inst / p.name).exists() for p in src.glob("*.py"))
print("yes" if same else "no")
PY
)
if [ "$current" != "yes" ] || [ "${RAILROUGH_REINSTALL:-0}" = "1" ]; then
    echo "== installing the railrough Python package from ./python"
    "$python" -m pip install --quiet ./python
fi

if [ -z "${RAILROUGH_CLI:-}" ]; then
    cargo build --release --quiet -p railrough-cli
fi
"$python" -c "import pyspark; print('pyspark', pyspark.__version__)"

echo "== Spark tests (local[2])"
export PYSPARK_PYTHON="${PYSPARK_PYTHON:-$(command -v "$python")}"
export RAILROUGH_CLI="${RAILROUGH_CLI:-$PWD/target/release/railrough}"
export RAILROUGH_SPARK_TESTS=required
# pyspark warns on pandas 3 on every conversion (the job converts plain numeric columns).
"$python" -m pytest python/tests/test_spark*.py -q -p no:cacheprovider \
    -W "ignore:PySpark does not yet fully support pandas:FutureWarning" \
    -W "ignore:The copy keyword is deprecated"
echo "spark-test.sh: $((SECONDS - start)) s"
