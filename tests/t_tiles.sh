#!/bin/bash
# t_tiles.sh BUILD: bands of one picture (--tile I/N), joined by --merge,
# are the whole render pixel for pixel (docs/distributed.md; src/tiles.h,
# render.h render_rows).  The scene, tests/tiles/all_effects.sdf, has every
# effect: soft and hard shadows, AO, fog, two bounces, emission, aa 2; its
# 71 rows do not divide by 2, 3 or 7, and bands cross the 32-row tiles.
#   PNG           N = 1, 2, 3, 7: the merged file is the whole render's
#                 file byte for byte (libpng writes the same rows the same
#                 way); a band is W x its rows
#   EXR + AOVs    N = 2, 7 with depth, normal, steps, stuck and error: every
#                 channel's stored values equal the whole render's
#                 (tests/exr_stats.py --digest; the headers differ by the
#                 time OpenImageIO writes in them)
#   refused       a bad I/N, an empty band, an 8-bit AOV, bands out of
#                 order, of two widths, of another format, JPEG: a message
#                 and the exit status, nothing written
#   the doc       the GNU parallel blocks of docs/distributed.md, cut from
#                 the doc and run as they stand: the merged picture is the
#                 whole render; the frames block, each frame its --time K/24 render
set -u
. "$(dirname "$0")/lib.sh"
need parallel python3 cmp seq
SDFC=$(sdfc_bin "${1:-build}")
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SCENE=$ROOT/tests/tiles/all_effects.sdf
temp_dir TMP
cd "$TMP" || exit 1
no_temps() { [ -z "$(find . -maxdepth 1 -name '.*.??????*' -print -quit)" ]; }
png_size() { python3 -c 'import struct,sys; d=open(sys.argv[1],"rb").read(24); print("%dx%d" % struct.unpack(">II", d[16:24]))' "$1"; }

"$SDFC" "$SCENE" -o whole.png --quiet || bad "the whole render (PNG)"

# ---- PNG -------------------------------------------------------------------------
for n in 1 2 3 7; do
    bands=()
    for ((i = 0; i < n; i++)); do
        "$SDFC" "$SCENE" -o "b$n-$i.png" --tile "$i/$n" --quiet || bad "--tile $i/$n"
        bands+=("b$n-$i.png")
    done
    if "$SDFC" --merge "m$n.png" "${bands[@]}" && cmp -s m$n.png whole.png; then
        ok "PNG, $n band(s) merged: the whole render's file, byte for byte"
    else
        bad "PNG, $n band(s): the merge differs from the whole render"
    fi
done
# band 3 of 7 of 71 rows: rows 30 to 40
expect_output "a band is W x its rows (3/7 of 96x71: 96x10)" "96x10" png_size b7-3.png
expect_output "the last band takes the rest (6/7: 96x11)" "96x11" png_size b7-6.png

# ---- EXR with AOVs -----------------------------------------------------------------
aov=depth,normal,steps,stuck,error
"$SDFC" "$SCENE" -o whole.exr --aov $aov --quiet || bad "the whole render (EXR)"
python3 "$ROOT/tests/exr_stats.py" --digest whole.exr > whole.digest
for n in 2 7; do
    bands=()
    for ((i = 0; i < n; i++)); do
        "$SDFC" "$SCENE" -o "b$n-$i.exr" --tile "$i/$n" --aov $aov --quiet || bad "--tile $i/$n (EXR)"
        bands+=("b$n-$i.exr")
    done
    if "$SDFC" --merge "m$n.exr" "${bands[@]}" &&
        python3 "$ROOT/tests/exr_stats.py" --digest "m$n.exr" > "m$n.digest" &&
        [ "$(wc -l < whole.digest)" -eq 10 ] && cmp -s "m$n.digest" whole.digest; then
        ok "EXR with AOVs, $n bands merged: every channel's values are the whole render's"
    else
        bad "EXR, $n bands: $(diff whole.digest "m$n.digest" 2>&1 | head -n 6)"
    fi
done

# ---- refused ---------------------------------------------------------------------
expect_status "--tile 3/3: I counts from 0" 2 "I from 0 to 2 for N = 3" \
    "$SDFC" "$SCENE" -o x.png --tile 3/3
expect_status "--tile 1/0" 2 "N from 1 to" "$SDFC" "$SCENE" -o x.png --tile 1/0
expect_status "--tile 2" 2 "needs I/N" "$SDFC" "$SCENE" -o x.png --tile 2
expect_status "--tile 0/50 of a 10-row picture: no rows" 2 "has 10 rows, too few for 50 bands" \
    "$SDFC" "$SCENE" -o x.png --size 10x10 --tile 0/50
expect_status "--tile with an 8-bit AOV (a heatmap of the whole range)" 2 "needs an .exr" \
    "$SDFC" "$SCENE" -o x.png --tile 0/2 --aov depth
expect_status "--tile with --check" 2 "only for rendering" "$SDFC" --check "$SCENE" --tile 0/2
expect_status "--merge: the 11-row last band first" 3 "'b7-6.png' has 11 rows where band 0 of 7" \
    "$SDFC" --merge x.png b7-6.png b7-1.png b7-2.png b7-3.png b7-4.png b7-5.png b7-0.png
"$SDFC" "$SCENE" -o narrow.png --size 50x36 --tile 1/2 --quiet
expect_status "--merge: bands of two widths" 3 "'narrow.png' is 50 pixels wide" \
    "$SDFC" --merge x.png b2-0.png narrow.png
expect_status "--merge: an EXR band into a PNG" 3 "not a .png file" \
    "$SDFC" --merge x.png b2-0.png b2-1.exr
expect_status "--merge into JPEG: lossy, refused" 3 "JPEG is lossy" \
    "$SDFC" --merge x.jpg b2-0.png b2-1.png
expect_status "--merge without bands" 2 "needs the bands" "$SDFC" --merge x.png
expect_status "--merge of a missing band" 3 "cannot read 'nope.png'" \
    "$SDFC" --merge x.png b2-0.png nope.png
if [ ! -e x.png ] && [ ! -e x.jpg ] && no_temps; then
    ok "refused merges wrote nothing, left no temporary"
else
    bad "refused merges left: $(ls -A | grep -v '^[bmw]')"
fi
help=$("$SDFC" --help)
if grep -q -- '--tile I/N' <<<"$help" && grep -q -- '--merge OUT BAND' <<<"$help"; then
    ok "--help lists --tile and --merge"
else
    bad "--help lists --tile and --merge"
fi

# ---- the blocks of docs/distributed.md, as they stand --------------------------------
# doc_block MARK: the ```sh block after the line holding MARK
doc_block() {
    awk -v mark="$1" 'index($0, mark) { found = 1; next }
        found && /^```sh$/ { inside = 1; next }
        inside && /^```$/ { exit }
        inside { print }' "$ROOT/docs/distributed.md"
}
mkdir -p doc/bin && ln -s "$SDFC" doc/bin/sdfc
cp "$SCENE" doc/scene.sdf
block=$(doc_block "runs this block as it stands")
if [ -n "$block" ] && grep -q '^parallel ' <<<"$block" &&
    (cd doc && PATH=$TMP/doc/bin:$PATH bash -eu -c "$block") &&
    cmp -s doc/picture.png whole.png; then
    ok "docs/distributed.md's GNU parallel bands, as written: the whole render"
else
    bad "docs/distributed.md's GNU parallel block: $(printf '%s' "$block" | head -n 3)"
fi

block=$(doc_block "runs this frames block as it stands")
rm -f doc/frame-*.png
if [ -n "$block" ] && grep -q -- '--frames' <<<"$block" &&
    (cd doc && PATH=$TMP/doc/bin:$PATH bash -eu -c "$block"); then
    same=0 frames=0
    for f in doc/frame-*.png; do
        k=${f#doc/frame-}
        k=$((10#${k%.png}))
        frames=$((frames + 1))
        "$SDFC" doc/scene.sdf -o "direct-$k.png" --time "$k/24" --quiet &&
            cmp -s "$f" "direct-$k.png" && same=$((same + 1))
    done
    if [ "$frames" -eq 24 ] && [ "$same" -eq "$frames" ]; then
        ok "docs/distributed.md's GNU parallel frames, as written: $frames frames, each its --time render"
    else
        bad "frames: $same of $frames frames (24 wanted) equal their direct render"
    fi
else
    bad "docs/distributed.md's GNU parallel frames block failed"
fi

summary tiles
