#!/bin/bash
# t_time.sh BUILD: the builtin 'time', --time, --frames and sdfc_time in
# GLSL (docs/language.md "Time", docs/cli.md "Animation", docs/glsl.md).
#   --time        a moving scene's picture changes with it, a still one's
#                 does not; K/N is the float of frame K at N fps
#   --frames      writes exactly the frames asked, each the --time K/N
#                 render byte for byte (images and meshes); refusals
#   GLSL          the snippet of a moving scene heads with the needs line
#                 and has no bounds, a still one has neither line; numbers
#                 of shapes made from time are written over sdfc_time; the
#                 cross-check passes at two times whose fields differ
set -u
. "$(dirname "$0")/lib.sh"
need cmp
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
ROOT=$(cd "$(dirname "$0")/.." && pwd)
MOVING=$ROOT/examples/animation.sdf
STILL=$ROOT/examples/sphere.sdf
temp_dir TMP
cd "$TMP" || exit 1
R=(--size 64x48 --quiet)

# ---- --time ------------------------------------------------------------------------
"$SDFC" "$MOVING" -o m0.png --time 0 "${R[@]}" && "$SDFC" "$MOVING" -o m1.png --time 0.5 "${R[@]}"
if [ -s m0.png ] && [ -s m1.png ] && ! cmp -s m0.png m1.png; then
    ok "--time: the moving scene's picture at 0.5 differs from the one at 0"
else
    bad "--time 0 and --time 0.5 of examples/animation.sdf give the same picture (or none)"
fi
"$SDFC" "$STILL" -o s0.png "${R[@]}" && "$SDFC" "$STILL" -o s1.png --time 3 "${R[@]}"
check "--time: a scene that does not read it is the same picture" cmp s0.png s1.png
a=$("$SDFC" --at 1.2,1,0 --time 1/4 "$MOVING") b=$("$SDFC" --at 1.2,1,0 --time 0.25 "$MOVING")
c=$("$SDFC" --at 1.2,1,0 --time 0 "$MOVING")
if [ -n "$a" ] && [ "$a" = "$b" ] && [ "$a" != "$c" ]; then
    ok "--time 1/4 is --time 0.25, and not --time 0 ($a, $c)"
else
    bad "--time 1/4 gives '$a', 0.25 '$b', 0 '$c'"
fi

# ---- --frames ----------------------------------------------------------------------
mkdir fr
"$SDFC" "$MOVING" -o fr/f_%03d.png --frames 3..6 --fps 8 "${R[@]}"
expect_output "--frames 3..6: exactly frames 3, 4 and 5" "f_003.png
f_004.png
f_005.png" ls fr
for k in 3 4 5; do
    "$SDFC" "$MOVING" -o "t_$k.png" --time "$k/8" "${R[@]}"
    check "--frames: frame $k is the --time $k/8 render byte for byte" cmp "fr/f_00$k.png" "t_$k.png"
done
if [ -s fr/f_003.png ] && [ -s fr/f_004.png ] && ! cmp -s fr/f_003.png fr/f_004.png; then
    ok "--frames: frames 3 and 4 differ"
else bad "--frames: frames 3 and 4 are the same picture"; fi
"$SDFC" "$MOVING" -o m_%d.stl --frames 0..2 --mesh-res 24 --quiet 2>/dev/null &&
    "$SDFC" "$MOVING" -o m1.stl --time 1/24 --mesh-res 24 --quiet 2>/dev/null
if [ -s m_0.stl ] && [ -s m_1.stl ] && [ ! -e m_2.stl ] && cmp -s m_1.stl m1.stl; then
    ok "--frames with a mesh: m_0.stl and m_1.stl, the second the --time 1/24 mesh"
else
    bad "--frames 0..2 -o m_%d.stl: $(ls m_* 2>&1 | tr '\n' ' ')"
fi
for i in 0 1; do "$SDFC" "$MOVING" -o "b${i}_%02d.png" --frames 0..2 --tile "$i/2" "${R[@]}"; done
"$SDFC" --merge merged.png b0_01.png b1_01.png && "$SDFC" "$MOVING" -o whole1.png --time 1/24 "${R[@]}"
check "--frames with --tile: frame 1's two bands merged are its --time 1/24 picture" cmp merged.png whole1.png
"$SDFC" "$MOVING" -o st_%d.png --frames 0..2 --stats "${R[@]}" 2>stats.txt
if [ "$(grep -c '^frame: ' stats.txt)" -eq 2 ] && grep -q '^frame: 1$' stats.txt &&
    [ "$(grep -c '^rays' stats.txt)" -ge 2 ]; then
    ok "--frames --stats: a 'frame: K' line before each frame's counters"
else
    bad "--frames --stats: $(head -c 300 stats.txt)"
fi

mkdir refused
cd refused || exit 1
expect_status "--frames without %d in -o" 2 "no %d or %0Nd in it" \
    "$SDFC" "$MOVING" -o out.png --frames 0..2
expect_status "--frames with two %d" 2 "more than one %d" "$SDFC" "$MOVING" -o o_%d_%02d.png --frames 0..2
expect_status "--frames with %s" 2 "the only conversion is %d or %0Nd" \
    "$SDFC" "$MOVING" -o o_%s.png --frames 0..2
expect_status "--frames 3..3" 2 "B must be greater than A" "$SDFC" "$MOVING" -o o_%d.png --frames 3..3
expect_status "--frames 1-3" 2 "--frames needs A..B" "$SDFC" "$MOVING" -o o_%d.png --frames 1-3
expect_status "--frames with --time" 2 "--time does not go with it" \
    "$SDFC" "$MOVING" -o o_%d.png --frames 0..2 --time 1
expect_status "--frames with --watch" 2 "--frames does not go with it" \
    "$SDFC" "$MOVING" -o o_%d.png --frames 0..2 --watch
expect_status "--frames with --emit-glsl" 2 "--frames is only for rendering" \
    "$SDFC" --emit-glsl "$MOVING" --frames 0..2
expect_status "--fps without --frames" 2 "--fps is only for --frames" "$SDFC" "$MOVING" -o o.png --fps 24
expect_status "--time abc" 2 "--time needs seconds" "$SDFC" "$MOVING" -o o.png --time abc
check "the refusals wrote nothing" test -z "$(ls -A)"
cd .. || exit 1

# ---- GLSL --------------------------------------------------------------------------
"$SDFC" --emit-glsl "$MOVING" >moving.glsl
"$SDFC" --emit-glsl "$STILL" >still.glsl
if [ "$(sed -n 1p moving.glsl)" = "// needs: uniform float sdfc_time;" ] &&
    grep -q 'sdfc_time' <(grep -v '^//' moving.glsl) && ! grep -q '^// bounds:' moving.glsl; then
    ok "the moving snippet: '// needs: uniform float sdfc_time;', reads it, no bounds line"
else
    bad "the moving snippet's header: $(head -n 4 moving.glsl | tr '\n' '|')"
fi
if ! grep -q 'sdfc_time' still.glsl && grep -q '^// bounds:' still.glsl; then
    ok "the still snippet: no sdfc_time, its bounds"
else
    bad "the still snippet names sdfc_time or lost its bounds"
fi
"$SDFC" --emit-glsl=full "$MOVING" >full.glsl
"$SDFC" --emit-glsl=shadertoy "$MOVING" >toy.glsl
if grep -q '^uniform float sdfc_time;' full.glsl && ! grep -q 'sdfc_BOX_LO' full.glsl &&
    grep -q '^#define sdfc_time iTime' toy.glsl; then
    ok "full declares the uniform and clips to no box; shadertoy reads iTime"
else
    bad "full or shadertoy: no uniform sdfc_time / iTime, or a box"
fi

PARAMS=$ROOT/tests/scenes/time_params.sdf
"$SDFC" --emit-glsl "$PARAMS" >params.glsl
if grep -q 'sdfc_sphere(p - v, (0.5 + (0.1 \* sin(sdfc_time))))' params.glsl &&
    grep -q '^    vec3 v = vec3(sin(sdfc_time), 0.0, 0.0);$' params.glsl &&
    grep -q '^    float k = (0.2 + (0.1 \* cos(sdfc_time)));$' params.glsl &&
    grep -q '^    float r = (0.3 + (0.05 \* cos(sdfc_time)));$' params.glsl; then
    ok "numbers of shapes made from time stay expressions over sdfc_time (radius, offset, blend, a point function's argument)"
else
    bad "tests/scenes/time_params.sdf: a number made from time was folded: $(grep -c sdfc_time params.glsl) lines name sdfc_time"
fi
if "$SDFC" --cross-check "$STILL" >/dev/null 2>&1 || [ "${CI:-}" = true ]; then
    for t in 0 0.75; do
        expect_status "--cross-check --time $t" 0 '^PASS' "$SDFC" --cross-check --time "$t" "$MOVING"
        expect_status "--cross-check --time $t of time_params" 0 '^PASS' \
            "$SDFC" --cross-check --time "$t" "$PARAMS"
    done
    a=$("$SDFC" --at 1,0,0 --time 0 "$PARAMS") b=$("$SDFC" --at 1,0,0 --time 0.75 "$PARAMS")
    if [ -n "$a" ] && [ "$a" != "$b" ]; then ok "the two times are two fields ($a, $b at [1, 0, 0])"
    else bad "time_params at [1, 0, 0]: '$a' at 0, '$b' at 0.75"; fi
else
    echo "skip the cross-checks: no llvmpipe here"
fi

summary time
