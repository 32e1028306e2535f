#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 60), two at a time (JOBS=1 for one), at the
# lowest CPU priority, and prints each target's executions. Logs go to fuzz/logs/, findings to
# fuzz/artifacts/<target>/. Usage: [JOBS=N] [NO_BUILD=1] fuzz/run.sh [SECONDS] [TARGET...]
set -uo pipefail
cd "$(dirname "$0")"
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scene render obj mtl ply gltf)
jobs=${JOBS:-2}

# Release code with debug assertions and overflow checks, under AddressSanitizer (NO_BUILD=1
# runs the binaries already built).
if [ -z "${NO_BUILD:-}" ]; then
    nice -n 19 cargo +nightly fuzz build -O -a || exit 1
fi
[ -d corpus ] || ./seed.sh

max_len() {
    case $1 in
        scene | render) echo 4096 ;;
        mtl | ply) echo 8192 ;;
        *) echo 16384 ;;
    esac
}

run_one() {
    local target=$1 log
    log=logs/$target-$(date -u +%Y%m%dT%H%M%S).log
    mkdir -p "corpus/$target" "artifacts/$target" logs
    local dict=()
    [ -f "dict/$target.dict" ] && dict=("-dict=dict/$target.dict")
    nice -n 19 "target/x86_64-unknown-linux-gnu/release/$target" "corpus/$target" \
        -max_total_time="$seconds" -max_len="$(max_len "$target")" -rss_limit_mb=2048 \
        -timeout=10 -print_final_stats=1 -artifact_prefix="artifacts/$target/" "${dict[@]}" \
        >"$log" 2>&1
    local status=$?
    local execs speed
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    printf '%-7s %4ss  %12s execs  %8s exec/s  corpus %5s files  exit %s  %s\n' \
        "$target" "$seconds" "${execs:-?}" "${speed:-?}" "$(ls "corpus/$target" | wc -l)" \
        "$status" "$log"
    if [ $status -ne 0 ]; then
        grep -m3 -E 'panicked|ERROR: libFuzzer|SUMMARY|artifact' "$log" | sed 's/^/        /'
    fi
}

running=0
for target in "${targets[@]}"; do
    run_one "$target" &
    running=$((running + 1))
    if [ $running -ge "$jobs" ]; then
        wait -n
        running=$((running - 1))
    fi
done
wait
