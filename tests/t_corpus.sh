#!/bin/bash
# t_corpus.sh BUILD_DIR: a generated corpus of valid programs through every
# backend (docs/internals.md, "Tests").
#
# tests/corpus/gen.py writes CORPUS_N programs (default 200; 80 under
# SDFC_FAST=1, 30 under SDFC_SANITIZE=1) from seed CORPUS_SEED (default
# below), drawn from a type-directed grammar over the language and the
# stdlib: primitives, operators, methods, point and shape functions, field
# literals with lets, vars, loops, if/else, and the idioms users bring
# (shapes built and applied inside field bodies, the min of applied shapes
# over a loop).  For each program, two at a time (tests/corpus/check_one.sh):
#   check        `sdfc --check`: exit 0, or exit 1 with a diagnostic.  A
#                refusal is allowed but counted, by kind (the first error,
#                names and numbers normalised), and listed at the end;
# and for every accepted program, each of these must pass:
#   render       `-o x.png --size 64x48`: exit 0 and the file written
#   emit-glsl    `--emit-glsl` (and =full, =shadertoy): exit 0 and text
#   glslang      the snippet wrapped as GLSL ES 1.00 and 3.00, the full and
#                Shadertoy shaders, and the paste-box contract, as
#                tests/t_glsl_validate.sh checks them (tests/glsl_validate.py)
#   cross-check  `sdfc --cross-check`: PASS
# A crash, a sanitizer report or a time-out at any step fails.  The
# programs that fail are kept with their logs in BUILD/test-logs/corpus/;
# `python3 tests/corpus/gen.py SEED K+1 DIR K` writes program K again.
# The group fails when any accepted program fails a step, or when fewer
# than half the programs are accepted (the generator has drifted from the
# language).  Prints generated, accepted, refused by kind, failed by step.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
BUILD_ABS=${SDFC_BUILD:-$(cd "${1:-build}" && pwd)}
need python3 glslangValidator timeout xargs
need_sdfc

seed=${CORPUS_SEED:-20240611}
n=${CORPUS_N:-}
if [ -z "$n" ]; then
    n=200
    [ "${SDFC_FAST:-0}" = 1 ] && n=80
    [ "${SDFC_SANITIZE:-0}" = 1 ] && n=30
fi
echo "corpus: seed $seed, $n programs"
if [ "${SDFC_SANITIZE:-0}" = 1 ] && [ -z "${ASAN_OPTIONS:-}" ]; then
    # as tests/run.sh sets them: a sanitizer report never looks like exit 1
    export ASAN_OPTIONS="exitcode=86:abort_on_error=0"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=87"
    export LSAN_OPTIONS="exitcode=88:suppressions=$(pwd)/tests/lsan.supp"
fi

LOGS="$BUILD_ABS/test-logs/corpus"
rm -rf "$LOGS"
mkdir -p "$LOGS"
temp_dir tmp

if ! python3 tests/corpus/gen.py "$seed" "$n" "$tmp/progs" >"$tmp/gen.log" 2>&1; then
    bad "tests/corpus/gen.py $seed $n failed:"
    head -n 20 "$tmp/gen.log" | sed 's/^/     | /'
    summary corpus
    exit 1
fi
generated=$(find "$tmp/progs" -name 'c_*.sdf' | wc -l)
if [ "$generated" -ne "$n" ]; then bad "gen.py wrote $generated programs, not $n"; fi

# every program, two at a time
mkdir -p "$tmp/out" "$tmp/out/glsl"
find "$tmp/progs" -name 'c_*.sdf' -print0 | sort -z -V |
    xargs -0 -P "${CORPUS_JOBS:-2}" -I{} bash tests/corpus/check_one.sh "$SDFC" {} "$tmp/out" 2>"$tmp/xargs.err"

# the emitted GLSL of the accepted programs through glslangValidator
python3 tests/glsl_validate.py "$tmp/out/glsl" >"$tmp/glslang" 2>&1 ||
    echo "FAIL tests/glsl_validate.py: $(tail -n 3 "$tmp/glslang" | tr '\n' ' ')" >>"$tmp/glslang"

# keep program NAME and its log in $LOGS; print the head of the output
keep() {
    local name=$1
    cp "$tmp/progs/$name.sdf" "$LOGS/" 2>/dev/null
    [ -f "$tmp/out/$name.log" ] && cp "$tmp/out/$name.log" "$LOGS/$name.log"
}

accepted=0 warned=0 refused=0
declare -A refused_by refused_ex failed_by gl_fail
# glslang's verdicts by program (NAME or NAME@ENTRY): "FAIL NAME CHECK: why"
while read -r _ gname rest; do
    gl_fail[$gname]+="FAIL $gname $rest"$'\n'
done < <(grep -E '^FAIL c_' "$tmp/glslang")
for f in $(cd "$tmp/progs" && ls c_*.sdf | sort -V); do
    name=${f%.sdf}
    r=
    [ -f "$tmp/out/$name.result" ] && r=$(<"$tmp/out/$name.result")
    if [ -z "$r" ]; then r="fail harness"; fi
    case $r in
    refused\ *)
        refused=$((refused + 1))
        kind=${r#refused }
        refused_by[$kind]=$(( ${refused_by[$kind]:-0} + 1 ))
        if [ -z "${refused_ex[$kind]:-}" ]; then refused_ex[$kind]=$name; keep "$name"; fi
        ;;
    accepted*)
        accepted=$((accepted + 1))
        [ "$r" = "accepted warned" ] && warned=$((warned + 1))
        gl=${gl_fail[$name]:-}
        if [ -n "$gl" ]; then
            failed_by[glslang]=$(( ${failed_by[glslang]:-0} + 1 ))
            keep "$name"
            for t in paste full shadertoy; do cp "$tmp/out/glsl/$name.$t" "$LOGS/$name.$t" 2>/dev/null; done
            bad "$LOGS/$name.sdf: glslang:"
            head -n 3 <<<"$gl" | cut -c1-300 | sed 's/^/     | /'
        else
            ok "$name"
        fi
        ;;
    *)
        accepted=$((accepted + 1))
        st=${r#fail }
        failed_by[$st]=$(( ${failed_by[$st]:-0} + 1 ))
        keep "$name"
        bad "$LOGS/$name.sdf: $st:"
        grep -v '^\$ ' "$tmp/out/$name.log" 2>/dev/null | head -n 6 | cut -c1-200 | sed 's/^/     | /'
        ;;
    esac
done
if grep -q '^FAIL tests/glsl_validate.py' "$tmp/glslang"; then bad "$(grep '^FAIL tests/glsl_validate.py' "$tmp/glslang")"; fi
if [ -s "$tmp/xargs.err" ]; then bad "the workers: $(head -c 300 "$tmp/xargs.err")"; fi
if [ $((accepted * 2)) -lt "$generated" ]; then
    bad "only $accepted of $generated programs accepted: the generator no longer writes valid programs"
fi

echo
echo "generated: $generated (seed $seed)"
echo "accepted: $accepted ($warned with an audit warning)"
echo "refused: $refused"
for k in "${!refused_by[@]}"; do
    printf '  %5d  %s  (e.g. %s)\n' "${refused_by[$k]}" "$k" "$LOGS/${refused_ex[$k]}.sdf"
done | sort -rn
nf=0
for k in "${!failed_by[@]}"; do nf=$((nf + failed_by[$k])); done
echo "failed: $nf"
for k in "${!failed_by[@]}"; do printf '  %5d  %s\n' "${failed_by[$k]}" "$k"; done | sort -rn
[ "$nf" -gt 0 ] && echo "failing programs and their logs: $LOGS"
summary "corpus of $generated: $accepted accepted, $refused refused, $nf failed"
