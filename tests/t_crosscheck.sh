#!/bin/bash
# t_crosscheck.sh BUILD_DIR: the GLSL backend against the CPU backend, on
# Mesa's llvmpipe (no GPU), for every example (effect scenes included).
#
#   numeric  `sdfc --cross-check X.sdf`: at least 4,096 points (grid over the
#            bounds + points within a pixel of the surface), PASS, i.e.
#            |d_gl - d_cpu| <= 1e-4 max(1, |d_cpu|); the max over all
#            examples is printed.
#   image    the full shader rendered on llvmpipe (`sdfc --gl-render X.sdf
#            --size 256x256 -o gl.png`) against the CPU render of the same
#            camera and size: at least 99.5% of the pixels within 8/255 per
#            channel, compared sRGB-encoded 8-bit (tests/imgdiff.py); on
#            failure the diff image goes beside the test log
#            (BUILD/test-logs/crosscheck-NAME.diff.png, red = off).
# CROSSCHECK_EXAMPLES="a.sdf b.sdf" picks the scenes (default: every
# example and tests/scenes; SDFC_FAST=1: the first three; SDFC_SANITIZE=1:
# the first six).
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
BUILD_ABS=${SDFC_BUILD:-$(cd "${1:-build}" && pwd)}
need python3
need_sdfc

shopt -s nullglob
if [ -n "${CROSSCHECK_EXAMPLES:-}" ]; then
    read -r -a scenes <<<"$CROSSCHECK_EXAMPLES"
else
    # the examples, then one scene per effect and the hard numerical cases
    scenes=(examples/*.sdf tests/scenes/*.sdf)
    [ "${SDFC_FAST:-0}" = 1 ] && scenes=("${scenes[@]:0:3}")
    # the sanitizer pass: the cross-check's own code under ASan on a few
    # (the plain pass compares every scene)
    [ "${SDFC_SANITIZE:-0}" = 1 ] && [ -z "${CROSSCHECK_EXAMPLES:-}" ] && scenes=("${scenes[@]:0:6}")
fi
[ ${#scenes[@]} -gt 0 ] || skip "no examples/*.sdf yet"

LOGS="$BUILD_ABS/test-logs"
mkdir -p "$LOGS"
temp_dir tmp

worst_rel=0 worst_scene=-

for s in "${scenes[@]}"; do
    name=$(basename "$s" .sdf)

    # -- numeric
    out="$tmp/$name.cc"
    "$SDFC" --cross-check "$s" >"$out" 2>&1
    st=$?
    points=$(stat_of points "$out")
    rel=$(stat_of max_rel "$out")
    if [ $st -eq 0 ] && grep -qx PASS "$out" && [ -n "$points" ] && [ "$points" -ge 4096 ] &&
        [ -n "$rel" ]; then
        ok "$name numeric: points $points max_abs $(stat_of max_abs "$out") p99_abs $(stat_of p99_abs "$out") max_rel $rel"
        if awk "BEGIN { exit !($rel > $worst_rel) }"; then
            worst_rel=$rel worst_scene=$name
        fi
    else
        bad "$name numeric (exit $st, points '${points:-?}'):"
        sed 's/^/     | /' "$out" | head -n 20
    fi

    # -- image
    cpu="$tmp/$name.cpu.png" gl="$tmp/$name.gl.png" diff="$LOGS/crosscheck-$name.diff.png"
    rm -f "$diff"
    if ! "$SDFC" "$s" --size 256x256 --quiet -o "$cpu" >"$tmp/cpu.log" 2>&1; then
        bad "$name image: the CPU render failed:"
        sed 's/^/     | /' "$tmp/cpu.log" | head -n 20
        continue
    fi
    if ! "$SDFC" --gl-render "$s" --size 256x256 -o "$gl" >"$tmp/gl.log" 2>&1; then
        bad "$name image: the llvmpipe render (--gl-render) failed:"
        sed 's/^/     | /' "$tmp/gl.log" | head -n 20
        continue
    fi
    if cmp=$(python3 tests/imgdiff.py "$cpu" "$gl" --tol 8 --min-frac 0.995 --diff "$diff"); then
        ok "$name image: $cmp"
    else
        cp "$cpu" "$LOGS/crosscheck-$name.cpu.png" 2>/dev/null
        cp "$gl" "$LOGS/crosscheck-$name.gl.png" 2>/dev/null
        bad "$name image: $cmp (CPU, GL and diff images in $LOGS/crosscheck-$name.*.png)"
    fi
done

# A failing cross-check says where: sin of 1e30-sized arguments, which
# libm reduces exactly and llvmpipe does not, so the two disagree.
printf 'scene sdf(p) { return length(p) - 1.0 + 0.5 * sin(1.0e30 * p.x * p.y + 3.0e29 * p.z); }.lipschitz(70000);\n' \
    > "$tmp/disagree.sdf"
"$SDFC" --cross-check "$tmp/disagree.sdf" > "$tmp/disagree.out" 2>&1
st=$?
if [ $st -eq 1 ] && grep -q '^FAIL$' "$tmp/disagree.out" &&
    grep -Eq '^worst point: [-0-9.e]+,[-0-9.e]+,[-0-9.e]+$' "$tmp/disagree.out" &&
    grep -Eq '^there: glsl [-0-9.e]+, cpu [-0-9.e]+$' "$tmp/disagree.out" &&
    grep -Eq '^points past the tolerance: [0-9]+ of [0-9]+$' "$tmp/disagree.out" &&
    grep -q '^shape there: sdf (line 1)$' "$tmp/disagree.out" &&
    grep -Eq "^look again: sdfc --at [-0-9.e,]+ $tmp/disagree.sdf\$" "$tmp/disagree.out"; then
    ok "a failing cross-check says where, both answers, the shape and the command"
else
    bad "a failing cross-check (exit $st):"
    sed 's/^/     | /' "$tmp/disagree.out" | head -n 20
fi

echo "numeric max_rel over ${#scenes[@]} scenes: $worst_rel ($worst_scene)"
summary
