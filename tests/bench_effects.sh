#!/bin/bash
# bench_effects.sh BUILD [W H] [IMAGES_DIR]: the cost of each effect on one
# scene.  Renders the same scene plain and with one effect declared at a
# time (then all of them), and prints, per variant, the field evaluations
# per pixel (exact, from --stats) and the render time relative to the plain
# one (time.ms of --stats, best of 5 runs, after one warm-up render).  With IMAGES_DIR, also keeps
# each variant's picture there as effect_NAME.png (docs/effects.md).
set -eu
BUILD=$(cd "${1:-build}" && pwd)
W=${2:-640}
H=${3:-480}
IMAGES=${4:+$(cd "$4" && pwd)}
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "$BUILD")
need_sdfc
temp_dir TMP

# The scene: a template with one marker line per effect.
scene() {  # $1 light-shadow, $2 render extras, $3 floor extras
    cat <<SDF
let ball = sphere(0.5).translate([-0.9, 0.5, 0.3]).color([0.85, 0.3, 0.2]);
let ring = torus(0.5, 0.15).rotate_x(90).translate([0.4, 0.65, -0.4]).color([0.3, 0.6, 0.85]);
let post = round_box([0.25, 0.5, 0.25], 0.05).translate([1.2, 0.5, 0.5]).color([0.9, 0.85, 0.7]);
let floor = material(plane([0, 1, 0], 0), { color: [0.5, 0.5, 0.52]; $3 });
camera { from: [0.5, 1.8, 4.5]; at: [0.1, 0.4, 0]; fov: 45; }
light  { dir: [-1.5, -2, -1]; color: [1, 0.95, 0.9]; $1 }
render { size: [$W, $H]; background: [0.6, 0.7, 0.85]; $2 }
scene ball | ring | post | floor;
SDF
}

variant() {  # name, shadow, render extras, floor extras
    scene "$2" "$3" "$4" > "$TMP/$1.sdf"
}
variant plain       ""                 ""                    ""
variant hard_shadow "shadow: hard;"    ""                    ""
variant soft_shadow "shadow: soft(4);"  ""                    ""
variant ao          ""                 "ao: 5;"              ""
variant fog         ""                 "fog: 0.05;"          ""
variant reflect     ""                 "bounces: 1;"         "reflect: 0.4;"
variant aa2         ""                 "aa: 2;"              ""
variant aa3         ""                 "aa: 3;"              ""
variant all         "shadow: soft(4);"  "ao: 5; fog: 0.05; aa: 2; bounces: 1;" "reflect: 0.4;"

printf 'effect costs: %dx%d, one scene (tests/bench_effects.sh), best of 5\n' "$W" "$H"
printf '%-12s %12s %10s %10s %10s %10s %10s %10s\n' variant evals/pixel shadow ao reflect time.ms relative rays
base=""
"$SDFC" "$TMP/plain.sdf" -o "$TMP/warm.png" --quiet      # warm-up: caches, clocks
for v in plain hard_shadow soft_shadow ao fog reflect aa2 aa3 all; do
    best=""
    for run in 1 2 3 4 5; do
        "$SDFC" "$TMP/$v.sdf" -o "$TMP/$v.png" --stats --quiet 2> "$TMP/$v.stats"
        t=$(stat_of time.ms "$TMP/$v.stats")
        if [ -z "$best" ] || awk "BEGIN{exit !($t < $best)}"; then best=$t; fi
    done
    total=$(stat_of evals.total "$TMP/$v.stats")
    [ -z "$base" ] && base=$best
    awk -v v="$v" -v total="$total" -v px=$((W * H)) -v t="$best" -v base="$base" \
        -v sh="$(stat_of evals.shadow "$TMP/$v.stats")" -v ao="$(stat_of evals.ao "$TMP/$v.stats")" \
        -v rf="$(stat_of evals.reflect "$TMP/$v.stats")" -v rays="$(stat_of rays "$TMP/$v.stats")" \
        'BEGIN { printf "%-12s %12.1f %10.1f %10.1f %10.1f %10.1f %9.2fx %10d\n", v, total/px, sh/px, ao/px, rf/px, t, t/base, rays }'
    if [ -n "$IMAGES" ]; then cp "$TMP/$v.png" "$IMAGES/effect_$v.png"; fi
done
