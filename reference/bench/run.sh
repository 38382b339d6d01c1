#!/usr/bin/env bash
# Throughput benchmark of issue 9: `railrough derive` against the pandas + scipy script
# (derive_scipy.py) on the same 10-minute 25.6 kHz recording, end to end (reading the CSV
# included), with hyperfine (Debian package `hyperfine`), and the peak memory of both.
#
#   reference/bench/run.sh [WORKDIR]      # default WORKDIR: /tmp/railrough-bench
#
# Needs: cargo, python3 with numpy, scipy and pandas, hyperfine, /usr/bin/time (package
# `time`). The recording (0.5 GB) is written to WORKDIR and left there; delete it after.
set -euo pipefail
cd "$(dirname "$0")/../.."
work="${1:-/tmp/railrough-bench}"
mkdir -p "$work"
rec="$work/rec10.csv"
model="examples/table1.toml"

cargo build --release -p railrough-cli --bin railrough --example gen_long_recording
if [ ! -s "$rec" ]; then
    target/release/examples/gen_long_recording "$rec" --minutes 10 --rate 25600 --speed 20
fi

# The script implements the paper's literal Eq. (1) (point |H|^2), which is railrough's
# --point-h; --compare prints the largest band-level difference against that document, a
# check that both compute the same thing. The timed railrough run is the default, which
# also applies the Hann-window shape correction to |H|^2 (more work, not less).
target/release/railrough -q derive "$rec" --model "$model" --json --point-h > "$work/railrough-point-h.json"
# On some machines OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE are set for old OpenBLAS builds;
# they slow a current numpy, so they are unset for the script's runs only.
py=(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python3 reference/bench/derive_scipy.py)
"${py[@]}" "$rec" "$model" --json "$work/scipy.json" --compare "$work/railrough-point-h.json"

hyperfine --warmup 1 --runs 5 --export-markdown "$work/hyperfine.md" \
    -n railrough "target/release/railrough -q derive $rec --model $model --json > $work/railrough.json" \
    -n scipy "${py[*]} $rec $model --json $work/scipy.json"

for name in railrough scipy; do
    if [ "$name" = railrough ]; then
        cmd=(target/release/railrough -q derive "$rec" --model "$model" --json)
    else
        cmd=("${py[@]}" "$rec" "$model" --json "$work/scipy.json")
    fi
    /usr/bin/time -f "$name: peak RSS %M KB, %e s" "${cmd[@]}" > /dev/null
done
cat "$work/hyperfine.md"
