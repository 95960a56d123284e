#!/bin/sh
# Runs fuzz targets one after the other, single worker, each until SECONDS have
# passed or RUNS inputs have been executed (whichever comes first), on the corpus
# make_seeds wrote; logs go to logs/TARGET.log (git-ignored), crashes to
# artifacts/TARGET/. Build first: `RUSTC_BOOTSTRAP=1 cargo fuzz build` (or
# `cargo +nightly fuzz build`), then `./target/x86_64-unknown-linux-gnu/release/make_seeds corpus`.
#
#   ./run.sh SECONDS RUNS TARGET...        e.g. ./run.sh 600 2000000 ros2_cloud ros2_tf
set -eu
[ $# -ge 3 ] || { echo "usage: $0 SECONDS RUNS TARGET..." >&2; exit 2; }
seconds=$1 runs=$2
shift 2
bin=target/x86_64-unknown-linux-gnu/release
mkdir -p logs
for t in "$@"; do
    mkdir -p "corpus/$t" "artifacts/$t"
    echo "== $t: up to ${seconds}s or $runs runs" >&2
    status=0
    "$bin/$t" "corpus/$t" -max_total_time="$seconds" -runs="$runs" -max_len=70000 \
        -rss_limit_mb=2048 -timeout=20 -print_final_stats=1 \
        -artifact_prefix="artifacts/$t/" >"logs/$t.log" 2>&1 || status=$?
    grep -E "^(stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb)|DONE|cov:" "logs/$t.log" | tail -4 >&2
    [ "$status" -eq 0 ] || echo "!! $t exited $status (see logs/$t.log)" >&2
done
