#!/bin/bash
# check_one.sh SDFC PROGRAM OUT_DIR: the steps of tests/t_corpus.sh for one
# program, run by it two at a time.
#
# Writes OUT_DIR/NAME.result, one line:
#   refused KIND            `sdfc --check` said no (KIND: its first error,
#                           names and numbers normalised)
#   accepted [warned]       every step passed (warned: --check printed an
#                           audit warning)
#   fail STEP               STEP failed: check, render, emit-glsl, emit-full,
#                           emit-shadertoy or cross-check (a crash, a
#                           sanitizer report, a time-out, a wrong exit status,
#                           no output); the output is in OUT_DIR/NAME.log
# and, for accepted programs, the three GLSL targets as
# OUT_DIR/glsl/NAME.{paste,full,shadertoy} for tests/glsl_validate.py.
set -u
SDFC=$1 prog=$2 out=$3
name=$(basename "$prog" .sdf)
log="$out/$name.log"
work="$out/work.$name"
mkdir -p "$work" "$out/glsl"
: >"$log"
STEP_TIMEOUT=${CORPUS_STEP_TIMEOUT:-120}
CRASH='AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|runtime error:|Assertion .* failed|internal error|Segmentation fault|stack overflow|double free|core dumped'

# step NAME CMD...: runs CMD with a time limit, its output in $work/NAME.txt
# and appended to the log; sets st.
step() {
    local what=$1
    shift
    timeout -k 5 "$STEP_TIMEOUT" "$@" >"$work/$what.txt" 2>"$work/$what.err"
    st=$?
    { echo "\$ sdfc ${*:2}  (exit $st)"; cat "$work/$what.err"; } >>"$log"
}

# crashed NAME: a signal, a time-out (124, 128 + N), a sanitizer's exit
# status (86-88, set by tests/run.sh) or a crash report in that step
crashed() {
    if [ "$st" -ge 124 ] || { [ "$st" -ge 86 ] && [ "$st" -le 88 ]; }; then return 0; fi
    grep -Eq "$CRASH" "$work/$1.err" "$work/$1.txt"
}

finish() {
    echo "$1" >"$out/$name.result"
    rm -rf "$work"
    exit 0
}

step check "$SDFC" --check "$prog"
if crashed check || { [ $st -ne 0 ] && [ $st -ne 1 ]; }; then
    finish "fail check"
fi
if [ $st -eq 1 ]; then
    msg=$(grep -m1 -E ': error: ' "$work/check.err" | sed -E 's/^.*: error: //')
    if [ -z "$msg" ]; then finish "fail check"; fi
    # the kind: quoted names and numbers normalised
    kind=$(sed -E "s/'[^']*'/'N'/g; s/[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?/#/g" <<<"$msg")
    finish "refused $kind"
fi
warned=
grep -q ': warning: ' "$work/check.err" && warned=" warned"

step render "$SDFC" "$prog" -o "$work/x.png" --size 64x48 --quiet
if [ $st -ne 0 ] || crashed render || [ ! -s "$work/x.png" ]; then finish "fail render"; fi

step emit-glsl "$SDFC" --emit-glsl "$prog"
if [ $st -ne 0 ] || crashed emit-glsl || [ ! -s "$work/emit-glsl.txt" ]; then finish "fail emit-glsl"; fi
cp "$work/emit-glsl.txt" "$out/glsl/$name.paste"
for t in full shadertoy; do
    step "emit-$t" "$SDFC" --emit-glsl=$t "$prog"
    if [ $st -ne 0 ] || crashed "emit-$t" || [ ! -s "$work/emit-$t.txt" ]; then
        rm -f "$out/glsl/$name.paste" "$out/glsl/$name.full"
        finish "fail emit-$t"
    fi
    cp "$work/emit-$t.txt" "$out/glsl/$name.$t"
done

step cross-check "$SDFC" --cross-check "$prog"
cat "$work/cross-check.txt" >>"$log"
if [ $st -ne 0 ] || crashed cross-check || ! grep -qx PASS "$work/cross-check.txt"; then
    finish "fail cross-check"
fi
finish "accepted$warned"
