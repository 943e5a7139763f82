#!/bin/bash
# t_settings.sh BUILD: a render field and the command-line option that
# overrides it accept the same values (one table: src/settings.c), at each
# end of the range, and refuse the same ones, with the same words.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
temp_dir TMP

# field option good bad: the scene and the option both take good, both refuse bad
both() {
    local field=$1 opt=$2 good=$3 bad=$4
    printf 'render { %s: %s; }\nscene sphere(1);\n' "$field" "$good" > "$TMP/good.sdf"
    printf 'render { %s: %s; }\nscene sphere(1);\n' "$field" "$bad" > "$TMP/bad.sdf"
    "$SDFC" --check "$TMP/good.sdf" > "$TMP/g.out" 2>&1; local sg=$?
    "$SDFC" --check "$TMP/bad.sdf" > "$TMP/b.out" 2>&1; local sb=$?
    "$SDFC" "$opt" "$good" --at 0,0,0 examples/sphere.sdf > "$TMP/og.out" 2>&1; local og=$?
    "$SDFC" "$opt" "$bad" --at 0,0,0 examples/sphere.sdf > "$TMP/ob.out" 2>&1; local ob=$?
    # the words after "must be" are the same in both messages
    local ws wo
    ws=$(sed -n 's/.* must be \(.*\), found .*/\1/p' "$TMP/b.out" | head -1)
    wo=$(sed -n 's/.* must be \(.*\), found .*/\1/p' "$TMP/ob.out" | head -1)
    if [ $sg -eq 0 ] && [ $og -eq 0 ] && [ $sb -eq 1 ] && [ $ob -eq 2 ] && [ -n "$ws" ] && [ "$ws" = "$wo" ]; then
        ok "$field / $opt: $good taken, $bad refused: must be $ws"
    else
        bad "$field / $opt: scene $sg/$sb, option $og/$ob, words '$ws' / '$wo'"
        cat "$TMP/b.out" "$TMP/ob.out"
    fi
}

both eps --eps 1000 1001
both eps --eps 0.000001 0
both max_steps --max-steps 1000000 1000001
both max_steps --max-steps 1 0
both relax --relax 1.999 2
both relax --relax 1 0.99
both max_dist --max-dist 1000000 2000000
both refine --refine 1000 1001
both width --width 16384 16385
both height --height 1 0

# --help prints the defaults the renderers use
"$SDFC" --help > "$TMP/help.out"
for want in "--eps E .*\(default 0\.5\)" "--max-steps N .*\(default 256," "--relax R .*\(default 1\)" \
            "--max-dist D .*\(default 100\)" "\(default 0\.01;"; do
    if grep -Eq -- "$want" "$TMP/help.out"; then ok "--help: $want"; else bad "--help lacks /$want/"; fi
done

# a scene without blocks renders as one with the documented defaults
# written out (docs/language.md, sections 9 and 10)
printf 'scene sphere(1);\n' > "$TMP/bare.sdf"
cat > "$TMP/explicit.sdf" <<'SDF'
camera { from: [0, 1, 5]; at: [0, 0, 0]; up: [0, 1, 0]; fov: 45; }
light { dir: [-1, -2, -1]; color: [1, 1, 1]; intensity: 1; }
render { size: [64, 48]; background: [0.7, 0.8, 1.0]; ambient: [0.08, 0.09, 0.11]; aa: 1; ao: 0;
         ao_radius: 0.5; fog: 0; bounces: 1; eps: 0.5; refine: 0.01; max_steps: 256; relax: 1;
         max_dist: 100; }
scene sphere(1);
SDF
"$SDFC" --quiet --size 64x48 "$TMP/bare.sdf" -o "$TMP/bare.png" &&
    "$SDFC" --quiet "$TMP/explicit.sdf" -o "$TMP/explicit.png"
if cmp -s "$TMP/bare.png" "$TMP/explicit.png"; then
    ok "defaults written out give the same image"
else
    bad "the documented defaults and the built-in ones differ"
fi
summary settings
