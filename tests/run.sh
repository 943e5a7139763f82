#!/bin/bash
# run.sh BUILD_DIR: the whole test suite (what `make test` runs).
#
# Groups, in order, one line each:
#   unit/test_*     every cmocka binary BUILD/tests/test_* (built by `make unit`)
#   golden          tests/golden.sh: tests/errors/*.sdf against their .err
#   closed_form     tests/closed_form.py BUILD
#   threads         tests/threads.sh: --threads 1 vs 2 give the same image and counts
#   mutate          tests/mutate.py BUILD N: mutated examples through --check
#   t_*.sh, *.test.sh   every such script under tests/ (GLSL, cross-check,
#                   browser, REPL, ...), run as `bash SCRIPT BUILD_DIR`
# then `N passed, M failed`; exit status 1 when anything failed.
#
# A group passes with exit 0, is skipped with exit 77 (a missing tool
# outside CI; under CI=true a skip counts as a failure) and fails otherwise.
# Its output goes to BUILD/test-logs/NAME.log; the last line is shown as its
# summary and the tail of the log when it fails.  SDFC_JOBS groups (default
# 2) run at once, the long ones first; their lines are printed in the order
# above.  The
# environment of the groups: see tests/lib.sh.
#
# SDFC_SANITIZE=1 (make test-asan): the same groups, fewer mutations, longer
# time limits.  SDFC_FAST=1 (make test-fast): fewer mutations and the
# optional groups' own quick modes.  MUTATE_N overrides the mutation count.
set -u

if [ $# -lt 1 ]; then
    echo "usage: tests/run.sh BUILD_DIR" >&2
    exit 2
fi
if [ ! -d "$1" ]; then
    echo "run.sh: no build folder $1 (run make first)" >&2
    exit 2
fi
BUILD_ABS=$(cd "$1" && pwd)
BUILD=$1
cd "$(dirname "$0")/.."
ROOT=$(pwd)

export SDFC="$BUILD_ABS/sdfc" SDFC_BUILD="$BUILD_ABS" SDFC_ROOT="$ROOT"
export SDFC_SANITIZE="${SDFC_SANITIZE:-0}" SDFC_FAST="${SDFC_FAST:-0}"
export CMOCKA_MESSAGE_OUTPUT=stdout
export LC_ALL=C.UTF-8
scale=1
if [ "$SDFC_SANITIZE" = 1 ]; then
    # A sanitizer report must never look like the scene's exit status 1.
    export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}exitcode=86:abort_on_error=0"
    export UBSAN_OPTIONS="${UBSAN_OPTIONS:+$UBSAN_OPTIONS:}print_stacktrace=1:halt_on_error=1:exitcode=87"
    export LSAN_OPTIONS="${LSAN_OPTIONS:+$LSAN_OPTIONS:}exitcode=88:suppressions=$ROOT/tests/lsan.supp"
    scale=3
fi
mutations=${MUTATE_N:-5000}
if [ "$SDFC_SANITIZE" = 1 ]; then mutations=${MUTATE_N:-500}; fi
if [ "$SDFC_FAST" = 1 ]; then mutations=${MUTATE_N:-300}; fi

LOGS="$BUILD_ABS/test-logs"
rm -rf "$LOGS"
mkdir -p "$LOGS"

passed=0 failed=0 skipped=0
failed_names=()

# cpu_now: sets cpu to the CPU seconds (user + system) of finished children
# of this shell.
cpu_now() {
    times >"$1"      # in this shell: in $(...) it would count a subshell's
    cpu=$(awk 'NR == 2 {
        n = split($0, f, " "); s = 0
        for (i = 1; i <= n; i++) { split(f[i], ms, "m"); s += ms[1] * 60 + ms[2] }
        print s }' "$1")
}

# run_one ID NAME TIMEOUT_S CMD...: runs one group (in a subshell) and leaves
# its status in .ID.st and its lines in .ID.out, then .ID.done.
run_one() {
    local id=$1 name=$2 limit=$(( $3 * scale )) log t0 t1 c0 c1 st status last
    shift 3
    log="$LOGS/${name//\//_}.log"
    t0=$(date +%s.%N)
    cpu_now "$LOGS/.$id.times"; c0=$cpu
    timeout -k 10 "$limit" "$@" >"$log" 2>&1 </dev/null
    st=$?
    t1=$(date +%s.%N)
    cpu_now "$LOGS/.$id.times"; c1=$cpu
    last=$(grep -v '^[[:space:]]*$' "$log" | tail -n 1 | cut -c1-100)
    if [ $st -eq 0 ]; then
        status=PASS
    elif [ $st -eq 77 ] && [ "${CI:-}" != true ]; then
        status=SKIP
    else
        status=FAIL
        if [ $st -eq 124 ] || [ $st -eq 137 ]; then last="timed out after ${limit} s"; fi
        if [ $st -eq 77 ]; then last="skipped, which CI counts as a failure: $last"; fi
    fi
    {
        printf '%-4s %-22s %6.1fs %6.1fs cpu  %s\n' "$status" "$name" \
            "$(awk "BEGIN { print $t1 - $t0 }")" "$(awk "BEGIN { print $c1 - $c0 }")" "$last"
        if [ $status = FAIL ]; then
            echo "     --- last lines of $log:"
            tail -n 25 "$log" | sed 's/^/     | /'
        fi
    } >"$LOGS/.$id.out"
    echo "$status $name" >"$LOGS/.$id.st"
    : >"$LOGS/.$id.done"
}

# flush: prints the finished groups' lines in the order they were listed.
flush() {
    local status name
    while [ -f "$LOGS/.$shown.done" ]; do
        cat "$LOGS/.$shown.out"
        read -r status name <"$LOGS/.$shown.st"
        case $status in
        PASS) passed=$((passed + 1)) ;;
        SKIP) skipped=$((skipped + 1)) ;;
        *) failed=$((failed + 1)); failed_names+=("$name") ;;
        esac
        shown=$((shown + 1))
    done
}

# group NAME TIMEOUT_S CMD...: lists a group (run later by run_groups).
specs=() names=()
group() {
    names+=("$1")
    specs+=("$(printf '%q ' "$@")")
}

# run_groups: runs the listed groups, SDFC_JOBS at a time, the long ones
# first (so that they do not end up alone at the end) and the rest in order.
run_groups() {
    local jobs_max=${SDFC_JOBS:-2} order=() i h long="t_browser t_corpus t_crosscheck mutate threads t_glsl_validate"
    for h in $long; do
        for i in "${!names[@]}"; do [ "${names[i]}" = "$h" ] && order+=("$i"); done
    done
    for i in "${!names[@]}"; do
        case " $long " in *" ${names[i]} "*) ;; *) order+=("$i") ;; esac
    done
    for i in "${order[@]}"; do
        while [ "$(jobs -rp | wc -l)" -ge "$jobs_max" ]; do
            wait -n
            flush
        done
        eval "run_one $i ${specs[i]}" &
        flush
    done
    wait
    flush
}
shown=0

mode=
[ "$SDFC_SANITIZE" = 1 ] && mode=" (ASan+UBSan)"
[ "$SDFC_FAST" = 1 ] && mode="$mode (fast)"
echo "== sdfc tests: $BUILD$mode"

if [ ! -x "$SDFC" ]; then
    echo "FAIL build: $SDFC does not exist"
    failed=$((failed + 1))
fi

# 1. unit tests
for src in tests/unit/test_*.c; do
    [ -e "$src" ] || continue
    name=$(basename "$src" .c)
    if [ ! -x "$BUILD_ABS/tests/$name" ]; then
        group "unit/$name" 5 sh -c "echo 'not built: $BUILD/tests/$name'; exit 1"
    else
        group "unit/$name" 300 "$BUILD_ABS/tests/$name"
    fi
done

# 2.-5. the data-driven groups
group golden 300 bash tests/golden.sh "$BUILD_ABS"
if [ -f tests/closed_form.py ]; then
    group closed_form 600 python3 tests/closed_form.py "$BUILD_ABS"
else
    group closed_form 5 sh -c "echo 'skip: tests/closed_form.py does not exist yet'; exit 77"
fi
group threads 300 bash tests/threads.sh "$BUILD_ABS"
group mutate 600 python3 tests/mutate.py "$BUILD_ABS" "$mutations"

# 6. plug-in groups
for t in tests/t_*.sh tests/*.test.sh; do
    [ -f "$t" ] || continue
    name=$(basename "$t"); name=${name%.sh}; name=${name%.test}
    group "$name" 600 bash "$t" "$BUILD_ABS"
done

run_groups

if [ $failed -gt 0 ]; then
    echo "failed: ${failed_names[*]} (logs in $LOGS)"
fi
if [ $skipped -gt 0 ]; then
    echo "$passed passed, $failed failed, $skipped skipped"
else
    echo "$passed passed, $failed failed"
fi
[ $failed -eq 0 ]
