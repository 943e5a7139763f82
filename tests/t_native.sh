#!/bin/bash
# t_native.sh BUILD: the fast paths give the same answers as the slow ones
# (docs/performance.md):
#
#   1. a PNG needs no image plugin: rendered with SDFC_IMAGE_PLUGIN pointing
#      nowhere it is written (right size), while an .exr then fails with the
#      plugin's error (so the check can fail);
#   2. --jit renders every example, every hard case (tests/hard) and the
#      typical scene (the examples alone under SDFC_SANITIZE=1) byte for
#      byte as the interpreter does (the native field
#      runs every instruction on its own; the interpreter takes constants
#      as immediates and fuses pairs: docs/performance.md), and says it
#      compiled (--stats);
#   3. --emit-c compiles with cc, and a driver written here prints the
#      same distances as --at, bit for bit (%.9g);
#   4. --jit without a compiler warns, exits 0 and renders the same image;
#   5. a union of 400 spheres (bounded part by part) renders identically
#      on 1, 2 and 3 threads, and like the same spheres with a plane 1000
#      above them, out of every ray's reach (which makes the scene
#      unbounded, so nothing is clipped by a box: the box loses nothing).
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
need python3 cc compare
temp_dir TMP
export XDG_CACHE_HOME="$TMP/cache"

same_pixels() {  # a.png b.png: true when no pixel differs
    local ae
    ae=$(compare -metric AE "$1" "$2" /dev/null 2>&1)
    [ "$ae" = 0 ]
}

# 1. PNG without the plugin
if SDFC_IMAGE_PLUGIN=/nonexistent/sdfc-image.so "$SDFC" examples/sphere.sdf -o "$TMP/p.png" \
        --size 64x48 --quiet 2>"$TMP/p.err" && [ "$(identify -format '%wx%h' "$TMP/p.png")" = 64x48 ]; then
    ok "a 64x48 PNG is written without the image plugin"
else
    bad "PNG without the plugin: $(head -n 1 "$TMP/p.err")"
fi
SDFC_IMAGE_PLUGIN=/nonexistent/sdfc-image.so "$SDFC" examples/sphere.sdf -o "$TMP/p.exr" \
    --size 64x48 --quiet 2>"$TMP/e.err"
st=$?
if [ $st -eq 3 ] && grep -q "image plugin" "$TMP/e.err"; then
    ok "an EXR without the plugin fails with its reason (exit 3)"
else
    bad "EXR without the plugin: exit $st, $(head -n 1 "$TMP/e.err")"
fi

# 2. --jit against the interpreter (the examples alone under
# SDFC_SANITIZE=1: the native field is cc's, not instrumented; what the
# sanitizers check is the C text's writer and the loader)
scenes="tests/bench/typical.sdf examples/*.sdf tests/hard/*.sdf"
[ "${SDFC_SANITIZE:-0}" = 1 ] && scenes="examples/*.sdf"
for s in $scenes; do
    n=$(basename "$(dirname "$s")")_$(basename "$s" .sdf)
    "$SDFC" "$s" -o "$TMP/i_$n.png" --size 200x150 --quiet 2>/dev/null
    if ! "$SDFC" "$s" -o "$TMP/j_$n.png" --size 200x150 --quiet --jit --stats 2>"$TMP/j.err"; then
        bad "$n --jit: $(head -n 1 "$TMP/j.err")"
    elif grep -q "warning: --jit" "$TMP/j.err" || ! grep -q "^jit.compile_ms: " "$TMP/j.err"; then
        bad "$n --jit did not compile: $(grep jit "$TMP/j.err" | head -n 1)"
    elif cmp -s "$TMP/i_$n.png" "$TMP/j_$n.png"; then
        ok "$n: --jit gives the interpreter's image"
    else
        bad "$n: --jit image differs from the interpreter's"
    fi
done

# 3. --emit-c against --at
"$SDFC" --emit-c examples/smooth.sdf -o "$TMP/field.c"
cat > "$TMP/main.c" <<'C'
#include <stdio.h>
#include <stdlib.h>
void sdfc_field(const float *x, const float *y, const float *z, int n, float *out);
int main(int argc, char **argv)
{
    for (int i = 1; i + 2 < argc; i += 3) {
        float x = strtof(argv[i], 0), y = strtof(argv[i + 1], 0), z = strtof(argv[i + 2], 0), d;
        sdfc_field(&x, &y, &z, 1, &d);
        printf("%.9g\n", d);
    }
    return 0;
}
C
if cc -O2 -ffp-contract=off -fno-math-errno -o "$TMP/field" "$TMP/field.c" "$TMP/main.c" -lm 2>"$TMP/cc.err"; then
    pts="0 0 0 -1.7 0.5 1 1.2 0.9 -0.7 0.3 -0.2 2.5 -3 1 -1"
    # shellcheck disable=SC2086
    got=$("$TMP/field" $pts)
    args=()
    set -- $pts
    while [ $# -ge 3 ]; do args+=(--at "$1,$2,$3"); shift 3; done
    want=$("$SDFC" "${args[@]}" examples/smooth.sdf)
    if [ "$got" = "$want" ]; then
        ok "--emit-c compiles and gives --at's distances"
    else
        bad "--emit-c: got '$got', --at says '$want'"
    fi
else
    bad "--emit-c does not compile: $(head -n 3 "$TMP/cc.err")"
fi

# 4. no compiler
if SDFC_CC=/nonexistent/cc "$SDFC" examples/smooth.sdf -o "$TMP/nc.png" --size 200x150 --quiet --jit \
        2>"$TMP/nc.err" && grep -q "warning: --jit: no C compiler" "$TMP/nc.err" &&
        same_pixels "$TMP/nc.png" "$TMP/i_examples_smooth.png"; then
    ok "--jit without a compiler warns and renders with the interpreter"
else
    bad "--jit without a compiler: $(head -n 1 "$TMP/nc.err")"
fi

# 5. many parts: threads and the box
sh tests/bench/spheres.sh 400 > "$TMP/s.sdf"
{ grep -v '^scene' "$TMP/s.sdf"; echo "scene $(sed -n 's/^scene \(.*\);$/\1/p' "$TMP/s.sdf") | plane([0, -1, 0], 1000);"; } \
    > "$TMP/sp.sdf"
for t in 1 2 3; do
    "$SDFC" "$TMP/s.sdf" -o "$TMP/s$t.png" --size 160x120 --threads "$t" --quiet
done
"$SDFC" "$TMP/sp.sdf" -o "$TMP/sp.png" --size 160x120 --quiet
if same_pixels "$TMP/s1.png" "$TMP/s2.png" && same_pixels "$TMP/s1.png" "$TMP/s3.png"; then
    ok "400 spheres: the same image on 1, 2 and 3 threads"
else
    bad "400 spheres: images differ between thread counts"
fi
# rays then start at the camera, not at the box: a few silhouette pixels
# may fall the other way (refinement to 0.01 px), never more
ae=$(compare -metric AE -fuzz 2% "$TMP/s1.png" "$TMP/sp.png" /dev/null 2>&1)
if [ "$ae" -le 20 ] 2>/dev/null; then
    ok "400 spheres: the part-by-part box clips nothing away ($ae pixels differ)"
else
    bad "400 spheres: $ae pixels differ from the unclipped render"
fi

summary native
