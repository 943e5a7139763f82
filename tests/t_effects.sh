#!/bin/bash
# t_effects.sh BUILD: effects cost nothing unless declared (docs/effects.md).
#
# For a plain scene and for the same scene with one effect declared at a
# time: the --stats counters of that effect are 0 without it and positive
# with it, the ray count follows aa, and the emitted full and shadertoy
# shaders contain the effect's code only when it is declared.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
temp_dir TMP

scene() {  # $1 light extras, $2 render extras, $3 floor material extras
    cat <<SDF
let ball = sphere(0.5).translate([-0.6, 0.5, 0]).color([0.85, 0.3, 0.2]);
let post = box([0.25, 0.5, 0.25]).translate([0.7, 0.5, 0]);
let floor = material(plane([0, 1, 0], 0), { color: [0.5, 0.5, 0.52]; $3 });
camera { from: [0, 1.5, 4]; at: [0, 0.4, 0]; fov: 45; }
light  { dir: [-1.5, -2, -1]; $1 }
render { size: [64, 48]; $2 }
scene ball | post | floor;
SDF
}

# NAME FILE: a --stats counter is 0 / above 0; NAME A B: the same in two files
zero() { [ "$(stat_of "$1" "$2")" = 0 ]; }
positive() { local v; v=$(stat_of "$1" "$2"); [ -n "$v" ] && [ "$v" -gt 0 ]; }
same() { local a; a=$(stat_of "$1" "$2"); [ -n "$a" ] && [ "$a" = "$(stat_of "$1" "$3")" ]; }
# TEXT FILE: the shader has / lacks TEXT
has() { grep -q -- "$1" "$2"; }
lacks() { [ -f "$2" ] && ! grep -q -- "$1" "$2"; }   # a missing file is no evidence: it fails

# what each effect leaves in the full shader
SHADOW_CODE='sdfc_shadow'
AO_CODE='sdfc_ao'
FOG_CODE='exp(-'
REFLECT_CODE='reflect(rd'
AA_CODE='for (int sy'

run() {  # name light render floor
    scene "$2" "$3" "$4" > "$TMP/$1.sdf"
    if ! "$SDFC" "$TMP/$1.sdf" -o "$TMP/$1.png" --stats --quiet --threads 2 2> "$TMP/$1.stats"; then
        bad "$1: render failed"; cat "$TMP/$1.stats"; return
    fi
    for target in full shadertoy; do
        if ! "$SDFC" --emit-glsl=$target "$TMP/$1.sdf" -o "$TMP/$1.$target.glsl" 2> "$TMP/$1.err"; then
            bad "$1: --emit-glsl=$target failed"; cat "$TMP/$1.err"
        fi
    done
}

run plain "" "" ""
run shadow "shadow: soft(8);" "" ""
run hard "shadow: hard;" "" ""
run ao "" "ao: 4;" ""
run fog "" "fog: 0.05;" ""
run reflect "" "bounces: 1;" "reflect: 0.5;"
run aa "" "aa: 2;" ""
run noreflect "" "bounces: 3;" ""          # bounces alone, no reflective material

P="$TMP/plain.stats"
check "plain: no shadow evaluations" zero evals.shadow "$P"
check "plain: no ao evaluations" zero evals.ao "$P"
check "plain: no reflection evaluations" zero evals.reflect "$P"
check "plain: one ray per pixel" [ "$(stat_of rays "$P")" = 3072 ]
check "shadow: shadow evaluations" positive evals.shadow "$TMP/shadow.stats"
check "hard shadow: shadow evaluations" positive evals.shadow "$TMP/hard.stats"
check "shadow: no ao evaluations" zero evals.ao "$TMP/shadow.stats"
check "ao: ao evaluations" positive evals.ao "$TMP/ao.stats"
check "ao: no shadow evaluations" zero evals.shadow "$TMP/ao.stats"
check "reflect: reflection evaluations" positive evals.reflect "$TMP/reflect.stats"
check "bounces without reflect: no reflection evaluations" zero evals.reflect "$TMP/noreflect.stats"
check "aa 2: four rays per pixel" [ "$(stat_of rays "$TMP/aa.stats")" = 12288 ]
check "fog: same evaluations as plain" same evals.total "$TMP/fog.stats" "$P"

for target in full shadertoy; do
    check "$target plain: no shadow code" lacks "$SHADOW_CODE" "$TMP/plain.$target.glsl"
    check "$target plain: no ao code" lacks "$AO_CODE" "$TMP/plain.$target.glsl"
    check "$target plain: no fog code" lacks "$FOG_CODE" "$TMP/plain.$target.glsl"
    check "$target plain: no reflection code" lacks "$REFLECT_CODE" "$TMP/plain.$target.glsl"
    check "$target plain: no aa loop" lacks "$AA_CODE" "$TMP/plain.$target.glsl"
    check "$target noreflect: no reflection code" lacks "$REFLECT_CODE" "$TMP/noreflect.$target.glsl"
    check "$target shadow: shadow code" has "$SHADOW_CODE" "$TMP/shadow.$target.glsl"
    check "$target ao: ao code" has "$AO_CODE" "$TMP/ao.$target.glsl"
    check "$target fog: fog code" has "$FOG_CODE" "$TMP/fog.$target.glsl"
    check "$target reflect: reflection code" has "$REFLECT_CODE" "$TMP/reflect.$target.glsl"
    check "$target aa: aa loop" has "$AA_CODE" "$TMP/aa.$target.glsl"
    check "$target shadow: no ao code" lacks "$AO_CODE" "$TMP/shadow.$target.glsl"
done

summary effects
