#!/bin/bash
# t_fuzz.sh BUILD: a short pass of the libFuzzer targets (tests/fuzz/,
# docs/reliability.md "Fuzzing"), which fails on any finding.
#
#   1. `make fuzz` into BUILD/fuzz (clang, ASan + UBSan, -Werror);
#   2. each of fuzz_scene, fuzz_glsl and fuzz_repl runs for FUZZ_SECONDS
#      (default 12; 8 under SDFC_FAST=1) from its seed corpus
#      (tests/fuzz/corpus/) with tests/fuzz/sdf.dict, the limits of the
#      long runs (-max_len=4096 -timeout=10 -rss_limit_mb=2048) and one
#      worker.  A crash, a sanitizer report, a timeout or running out of
#      memory stops the target with an error status and an artifact: the
#      test fails and shows its report and the input, base64.
#
# What it finds is kept in a temporary folder (the seed corpus is only read).
# Without clang or libFuzzer it skips (CI installs both: .ci/deps.sh).
# Under SDFC_SANITIZE=1 (make test-asan) it passes at once: the targets are
# sanitizer builds of their own, so a second pass adds nothing but time.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
BUILD_DIR=$(cd "${1:-build}" && pwd)
if [ "${SDFC_SANITIZE:-0}" = 1 ]; then
    echo "t_fuzz: passed in the plain suite (the fuzz targets are ASan + UBSan builds already)"
    exit 0
fi
need clang make base64
temp_dir TMP

echo 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n) { (void)d; (void)n; return 0; }' \
    >"$TMP/probe.c"
if ! clang -fsanitize=fuzzer,address,undefined -o "$TMP/probe" "$TMP/probe.c" >"$TMP/probe.log" 2>&1; then
    skip "clang cannot link libFuzzer ($(head -n 1 "$TMP/probe.log")); install libclang-rt-14-dev"
fi

if ! env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -j2 BUILD="$BUILD_DIR" fuzz >"$TMP/make.log" 2>&1; then
    bad "make fuzz fails:"
    grep -E 'error|warning' "$TMP/make.log" | head -n 20
    summary t_fuzz
    exit 1
fi
ok "make fuzz: the targets build with clang, no warning"

secs=${FUZZ_SECONDS:-12}
[ "${SDFC_FAST:-0}" = 1 ] && secs=${FUZZ_SECONDS:-8}
total=0
for t in scene glsl repl; do
    seeds=tests/fuzz/corpus/scene
    [ $t = repl ] && seeds=tests/fuzz/corpus/repl
    mkdir -p "$TMP/corpus_$t" "$TMP/art_$t"
    "$BUILD_DIR/fuzz/fuzz_$t" "$TMP/corpus_$t" "$seeds" -dict=tests/fuzz/sdf.dict \
        -max_len=4096 -timeout=10 -rss_limit_mb=2048 -max_total_time="$secs" \
        -artifact_prefix="$TMP/art_$t/" -print_final_stats=1 >"$TMP/$t.log" 2>&1
    st=$?
    runs=$(awk '/^stat::number_of_executed_units:/ { print $2 }' "$TMP/$t.log")
    rate=$(awk '/^stat::average_exec_per_sec:/ { print $2 }' "$TMP/$t.log")
    total=$((total + ${runs:-0}))
    artifact=$(find "$TMP/art_$t" -type f | head -n 1)
    if [ $st -eq 0 ] && [ -z "$artifact" ]; then
        ok "fuzz_$t: ${runs:-?} inputs in ${secs} s (${rate:-?}/s), no finding"
    else
        bad "fuzz_$t: exit $st, a finding:"
        grep -E -A 12 '^==[0-9]+==|runtime error|ALARM|out-of-memory|deadly signal' "$TMP/$t.log" \
            | head -n 40
        if [ -n "$artifact" ]; then
            echo "input ($(basename "$artifact"), base64):"
            head -c 600 "$artifact" | base64 -w 100
        fi
    fi
done
echo "t_fuzz: $total inputs in all"
summary t_fuzz
