#!/bin/bash
# t_mesh.sh BUILD: triangle meshes (docs/meshes.md).
#
# A sphere, a box, a torus and the CSG part of examples/booleans.sdf are
# meshed at RES (128; 64 under SDFC_SANITIZE=1) into STL and checked by
# tests/mesh_check.py (closed, consistently oriented, no zero-area
# triangle, one piece, V - E + F of their genus, the volume within 0.5% of
# the exact one) and by Debian's admesh (its facet count, no disconnected
# facets, no holes filled, no facet reversed); every vertex is measured
# with `sdfc --at` (batched) against 1/1000 of the bounds' diagonal.  At
# LOW (64; 32) the STL, OBJ and PLY of each are checked again (the STL's
# vertex fans as well: manifold) and must agree; the PLY of a coloured
# scene has colours.  The box must keep its corners and edges.  Then the
# cases around it: a noisy sphere at a low resolution, where loops must be
# cut to stay manifold; a plate thinner than the grid (a warning); an
# unbounded scene (exit 1, nothing written, an existing file kept); the
# options.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
need python3 admesh xargs
temp_dir tmp
res=128 low=64
if [ "${SDFC_SANITIZE:-0}" = 1 ]; then res=64 low=32; fi

check_py() { python3 tests/mesh_check.py "$@"; }

# near A B TOL: |A - B| <= TOL * |B|
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; exit !(d <= t * m) }'; }
# le A B: A <= B
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a <= b) }'; }

# The scenes: name, source, exact volume (empty: none known), V - E + F.
printf 'scene sphere(1).color([0.9, 0.35, 0.2]);\n' >"$tmp/sphere.sdf"
printf 'scene box([0.8, 0.5, 0.3]);\n' >"$tmp/box.sdf"
printf 'scene torus(1.0, 0.35).rotate_x(20);\n' >"$tmp/torus.sdf"
# booleans.sdf's (box & sphere) - three cylinders, alone: sharp edges,
# curved faces, three crossing holes (genus 5)
sed 's/^scene .*/scene part.color([0.85, 0.8, 0.7]);/; /^    | part/d' examples/booleans.sdf >"$tmp/part.sdf"
shapes="sphere box torus part"
declare -A volume=([sphere]=4.18879020 [box]=0.96 [torus]=2.41805 [part]=)
declare -A euler=([sphere]=2 [box]=2 [torus]=0 [part]=-8)

for s in $shapes; do
    out="$tmp/$s.stl"
    if ! "$SDFC" "$tmp/$s.sdf" -o "$out" --mesh-res "$res" --stats 2>"$tmp/$s.stats"; then
        bad "$s: sdfc failed: $(head -n 3 "$tmp/$s.stats")"
        continue
    fi
    tris=$(stat_of triangles "$tmp/$s.stats")
    diag=$(stat_of diagonal "$tmp/$s.stats")
    for k in triangles vertices time.ms vertex_error.max cells.evaluated cells.interval; do
        [ -n "$(stat_of "$k" "$tmp/$s.stats")" ] || bad "$s: --stats has no $k"
    done
    # the cost follows the surface: cells evaluated, at most twice those
    # the surface crosses, and under a fifth of the grid
    evald=$(stat_of cells.evaluated "$tmp/$s.stats") total=$(stat_of cells.total "$tmp/$s.stats")
    surf=$(stat_of cells.surface "$tmp/$s.stats")
    if le "$evald" "$((2 * surf))" && le "$((evald * 5))" "$total"; then
        ok "$s: the octree evaluates $evald of $total cells ($surf crossed)"
    else bad "$s: the octree evaluates $evald of $total cells ($surf crossed)"; fi
    if grep -q warning "$tmp/$s.stats"; then bad "$s: a warning: $(grep warning "$tmp/$s.stats")"; fi

    check_py "$out" --fast --points "$tmp/$s.pts" >"$tmp/$s.check" || { bad "$s: mesh_check failed"; continue; }
    c() { stat_of "$1" "$tmp/$s.check"; }
    if [ "$(c edges.open)" = 0 ] && [ "$(c edges.over)" = 0 ] && [ "$(c edges.unoriented)" = 0 ] &&
       [ "$(c triangles.degenerate)" = 0 ] && [ "$(c components)" = 1 ] && [ "$(c triangles)" = "$tris" ]; then
        ok "$s: $tris triangles, closed, oriented, no degenerate triangle, one piece"
    else
        bad "$s: $(tr '\n' ' ' <"$tmp/$s.check")"
    fi
    if [ "$(c euler)" = "${euler[$s]}" ]; then ok "$s: V - E + F = ${euler[$s]}"
    else bad "$s: V - E + F = $(c euler), want ${euler[$s]}"; fi
    if [ -n "${volume[$s]}" ]; then
        if near "$(c volume)" "${volume[$s]}" 0.005; then ok "$s: volume $(c volume), exact ${volume[$s]}"
        else bad "$s: volume $(c volume), exact ${volume[$s]} (more than 0.5% off)"; fi
    elif le 0 "$(c volume)"; then ok "$s: volume $(c volume) > 0 (outward normals)"
    else bad "$s: volume $(c volume) (inward normals?)"; fi

    # admesh reads the STL on its own and repairs what it finds: nothing
    admesh "$out" >"$tmp/$s.admesh" 2>&1
    a() { sed -n "s/^$1 *: *\([-0-9.]*\).*/\1/p" "$tmp/$s.admesh" | head -n 1; }
    if [ "$(a 'Number of facets')" = "$tris" ] && [ "$(a 'Total disconnected facets')" = 0 ] &&
       [ "$(a 'Facets with 1 disconnected edge')" = 0 ] && [ "$(a 'Facets added')" = 0 ] &&
       [ "$(a 'Facets removed')" = 0 ] && [ "$(a 'Facets reversed')" = 0 ] &&
       [ "$(a 'Backwards edges')" = 0 ] && [ "$(a 'Degenerate facets')" = 0 ] &&
       [ "$(a 'Number of parts')" = 1 ]; then
        ok "$s: admesh reads $tris facets, none disconnected, no hole, none reversed"
    else
        bad "$s: admesh says:"; sed -n '/Facet Status/,$p' "$tmp/$s.admesh" | head -20 | sed 's/^/     | /'
    fi

    # every vertex on the surface, as sdfc --at measures it
    sed 's/^/--at=/' "$tmp/$s.pts" | xargs -n 4000 "$SDFC" "$tmp/$s.sdf" >"$tmp/$s.d" 2>&1
    nd=$(wc -l <"$tmp/$s.d") np=$(wc -l <"$tmp/$s.pts")
    worst=$(awk '{ a = $1 < 0 ? -$1 : $1; if (a > m) m = a } END { printf "%.3g", m + 0 }' "$tmp/$s.d")
    if [ "$nd" = "$np" ] && [ "$np" -gt 0 ] && le "$worst" "$(awk -v d="$diag" 'BEGIN { print d / 1000 }')"; then
        ok "$s: $np vertices within $worst of the surface (diagonal $diag / 1000)"
    else
        bad "$s: $nd distances for $np vertices, the worst $worst (diagonal $diag)"
    fi
done

# The three formats at the lower resolution, each checked in full.
for s in $shapes; do
    counts=""
    for f in stl obj ply; do
        out="$tmp/$s.$low.$f"
        if ! "$SDFC" "$tmp/$s.sdf" -o "$out" --mesh-res "$low" 2>"$tmp/err"; then
            bad "$s.$f: sdfc failed: $(head -n 2 "$tmp/err")"
            continue
        fi
        # the vertex fans (the costly part) once, on the STL: the OBJ and
        # PLY hold the same triangles, and their counts are compared below
        fast=--fast fans=
        if [ "$f" = stl ]; then fast= fans=0; fi
        check_py "$out" $fast >"$tmp/c" || { bad "$s.$f: mesh_check failed"; continue; }
        if [ "$(stat_of edges.open "$tmp/c")" = 0 ] && [ "$(stat_of edges.over "$tmp/c")" = 0 ] &&
           [ "$(stat_of vertices.nonmanifold "$tmp/c")" = "$fans" ] && [ "$(stat_of edges.unoriented "$tmp/c")" = 0 ] &&
           [ "$(stat_of euler "$tmp/c")" = "${euler[$s]}" ]; then
            ok "$s.$f at $low: closed, ${fans:+manifold, }oriented, V - E + F = ${euler[$s]}"
        else
            bad "$s.$f at $low: $(tr '\n' ' ' <"$tmp/c")"
        fi
        counts="$counts $(stat_of triangles "$tmp/c")"
        if [ "$f" = ply ]; then
            want=0; case $s in sphere | part) want=1 ;; esac   # the scenes with a colour
            if [ "$(stat_of colors "$tmp/c")" = "$want" ]; then ok "$s.ply: colours $want"
            else bad "$s.ply: colours $(stat_of colors "$tmp/c"), want $want"; fi
        fi
    done
    read -r t1 t2 t3 <<<"$counts"
    if [ -n "${t3:-}" ] && [ "$t1" = "$t2" ] && [ "$t2" = "$t3" ]; then ok "$s: STL, OBJ, PLY: $t1 triangles each"
    else bad "$s: triangles of STL, OBJ, PLY:$counts"; fi
done
# the colour of the sphere's vertices is its own, sRGB-encoded: 0.9, 0.35, 0.2
python3 - "$tmp/sphere.$low.ply" <<'PY' && ok "sphere.ply: vertex colour (243, 160, 124)" || bad "sphere.ply: vertex colours"
import struct, sys
data = open(sys.argv[1], "rb").read()
end = data.index(b"end_header\n") + 11
r, g, b = struct.unpack_from("<3B", data, end + 12)
sys.exit(0 if (r, g, b) == (243, 160, 124) else 1)
PY

# The box's sharp features: its corners, and a vertex on each edge in every cell along it.
cell=$(stat_of cell "$tmp/box.stats")
check_py "$tmp/box.stl" --fast --box 0.8,0.5,0.3 >"$tmp/c"
cm=$(stat_of box.corner_max "$tmp/c") gap=$(stat_of box.edge_gap_max "$tmp/c")
if [ -n "$cm" ] && le "$cm" 1e-5; then ok "box: every corner within $cm of a vertex"
else bad "box: a corner $cm from the nearest vertex"; fi
if [ -n "$gap" ] && le "$gap" "$(awk -v c="$cell" 'BEGIN { print 2 * c }')"; then
    ok "box: vertices on every edge, at most $gap apart (cells of $cell)"
else bad "box: an edge $gap without a vertex on it (cells of $cell)"; fi

# Loops cut: a noisy sphere at a low resolution has ambiguous faces where
# plain dual contouring puts four triangles on an edge.
printf 'import "noise";\nscene rough(sphere(0.75), 0.4, 5.0, 3);\n' >"$tmp/rough.sdf"
splits=0
for r in 12 15 18; do
    "$SDFC" "$tmp/rough.sdf" -o "$tmp/rough.obj" --mesh-res "$r" --stats 2>"$tmp/rs" || { bad "rough at $r: sdfc failed"; continue; }
    splits=$((splits + $(stat_of vertices.split "$tmp/rs")))
    check_py "$tmp/rough.obj" >"$tmp/c"
    if [ "$(stat_of edges.open "$tmp/c")" = 0 ] && [ "$(stat_of edges.over "$tmp/c")" = 0 ] &&
       [ "$(stat_of vertices.nonmanifold "$tmp/c")" = 0 ] && [ "$(stat_of edges.unoriented "$tmp/c")" = 0 ]; then
        ok "rough sphere at $r: closed, manifold, oriented ($(stat_of vertices.split "$tmp/rs") loops cut)"
    else bad "rough sphere at $r: $(tr '\n' ' ' <"$tmp/c")"; fi
done
if [ "$splits" -gt 0 ]; then ok "rough sphere: $splits loops cut in all"
else bad "rough sphere: no loop was cut, so the case is not tested"; fi

# A plate thinner than the grid is reported, with where; a sphere is not.
printf 'scene box([1, 0.004, 1]) | sphere(0.5).translate([0, 0.6, 0]);\n' >"$tmp/plate.sdf"
expect_status "a plate thinner than the grid: a warning" 0 \
    'warning: [0-9]+ grid cells hold surface thinner than the mesh grid .* first near \[' \
    "$SDFC" "$tmp/plate.sdf" -o "$tmp/plate.stl" --mesh-res 32
expect_output "a sphere: no warning" "" "$SDFC" "$tmp/sphere.sdf" -o "$tmp/quiet.stl" --mesh-res 16

# Unbounded: an error that says what to do; nothing written; an existing file kept.
printf 'scene plane([0, 1, 0], 0);\n' >"$tmp/plane.sdf"
expect_status "an unbounded scene: exit 1, intersect it with a box" 1 'unbounded.*intersect it with a box' \
    "$SDFC" "$tmp/plane.sdf" -o "$tmp/none.stl"
if [ ! -e "$tmp/none.stl" ] && [ -z "$(ls -A "$tmp" | grep '^\.none')" ]; then ok "unbounded: no file, no temporary"
else bad "unbounded: a file was left"; fi
echo keep >"$tmp/kept.obj"
"$SDFC" "$tmp/plane.sdf" -o "$tmp/kept.obj" 2>/dev/null
if [ "$(cat "$tmp/kept.obj")" = keep ]; then ok "unbounded: an existing file is kept"; else bad "unbounded: the existing file changed"; fi

# Options.
expect_status "--mesh-res 2: out of range" 2 'mesh-res needs a whole number from 4 to 2048' \
    "$SDFC" "$tmp/sphere.sdf" -o "$tmp/x.stl" --mesh-res 2
expect_status "--mesh-res with an image: a usage error" 2 'mesh-res is only for meshes' \
    "$SDFC" "$tmp/sphere.sdf" -o "$tmp/x.png" --mesh-res 16
expect_status "--aov with a mesh: a usage error" 2 'only for images, not meshes' \
    "$SDFC" "$tmp/sphere.sdf" -o "$tmp/x.obj" --aov depth
expect_status "a folder that does not exist: exit 3 before the work" 3 'cannot write' \
    "$SDFC" "$tmp/sphere.sdf" -o "$tmp/no/such/x.ply"
help=$("$SDFC" --help)
if grep -q -- '--mesh-res' <<<"$help" && grep -q 'OUT.stl' <<<"$help" && grep -q 'obj' <<<"$help" &&
   grep -q 'ply' <<<"$help"; then ok "--help: --mesh-res and the mesh formats"; else bad "--help: no --mesh-res or formats"; fi

summary t_mesh
