#!/bin/bash
# t_silhouettes.sh BUILD: what the marcher guarantees, from the command line
# (docs/rendering.md, "Marching"), against closed forms computed here:
#
#   1. silhouettes at the pixel centre: two spheres seen off-axis; a pixel
#      is a hit in the PNG (not the background colour) exactly when its
#      centre ray meets a sphere, computed in double by the ray-sphere
#      quadratic.  Allowed: pixels whose centre ray passes within 0.02
#      pixel of a silhouette (the refinement's 0.01 px, plus rounding).
#      The same with --refine off must disagree (the half-pixel cone), so
#      the check can fail;
#   2. a scene 2000 away from the origin renders its sphere;
#   3. a field whose declared bound is too small warns at its source line
#      when rendered; one with a true bound does not.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
need python3
temp_dir TMP

# 1. two spheres, camera off-axis
cat > "$TMP/two.sdf" <<'SDF'
camera { from: [1.5, 0.8, 6]; at: [0.2, 0, 0]; fov: 40; }
render { size: [240, 180]; background: [0, 0, 0]; ambient: [1, 1, 1]; }
light { dir: [0, -1, 0]; color: [0, 0, 0]; }
scene sphere(1).translate([-0.7, 0, 0]) | sphere(0.6).translate([1.1, 0.3, -0.5]);
SDF
check_silhouettes() {  # png, max allowed wrong pixels outside the 0.02 px band
    python3 - "$1" "$2" <<'PY'
import math, sys
sys.path.insert(0, "tests")
from imgdiff import read_png
w, h, rows = read_png(sys.argv[1])
allowed = int(sys.argv[2])
cam_from, cam_at, fov = (1.5, 0.8, 6.0), (0.2, 0.0, 0.0), 40.0
spheres = [((-0.7, 0.0, 0.0), 1.0), ((1.1, 0.3, -0.5), 0.6)]
def sub(a, b): return [a[i] - b[i] for i in range(3)]
def dot(a, b): return sum(a[i] * b[i] for i in range(3))
def nrm(a):
    l = math.sqrt(dot(a, a)); return [x / l for x in a]
def cross(a, b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
f = nrm(sub(cam_at, cam_from)); r = nrm(cross(f, [0, 1, 0])); u = cross(r, f)
tf = math.tan(math.radians(fov / 2)); foot = 2 * tf / h
wrong = near = 0
for j in range(h):
    for i in range(w):
        x = (2 * (i + 0.5) / w - 1) * (w / h) * tf
        y = (1 - 2 * (j + 0.5) / h) * tf
        d = nrm([f[k] + x * r[k] + y * u[k] for k in range(3)])
        hit = False; margin = 1e9
        for c, rad in spheres:
            oc = sub(cam_from, c); b = dot(oc, d); cc = dot(oc, oc) - rad * rad
            # distance of the ray's line from the centre, against the radius
            t = -b; dist = math.sqrt(max(dot(oc, oc) - b * b, 0.0))
            if b * b - cc >= 0 and t > 0: hit = True
            if t > 0: margin = min(margin, abs(dist - rad) / (foot * t))
        px = rows[j][i]
        got = max(px) > 0
        if got != hit:
            if margin < 0.02: near += 1
            else: wrong += 1
print("wrong %d (beyond 0.02 px of a silhouette), %d within it" % (wrong, near))
sys.exit(0 if wrong <= allowed else 1)
PY
}
if "$SDFC" "$TMP/two.sdf" -o "$TMP/two.png" --quiet 2>"$TMP/err"; then
    if out=$(check_silhouettes "$TMP/two.png" 0); then ok "silhouettes at the pixel centre: $out"
    else bad "silhouettes at the pixel centre: $out"; fi
else
    bad "render two spheres: $(head -n 1 "$TMP/err")"
fi
if "$SDFC" "$TMP/two.sdf" -o "$TMP/cone.png" --quiet --refine off 2>"$TMP/err"; then
    if out=$(check_silhouettes "$TMP/cone.png" 50); then bad "--refine off should fatten silhouettes: $out"
    else ok "--refine off fattens silhouettes (the check can fail): $out"; fi
else
    bad "render two spheres --refine off: $(head -n 1 "$TMP/err")"
fi

# 2. far from the origin
cat > "$TMP/far.sdf" <<'SDF'
camera { from: [2000, 0, 6]; at: [2000, 0, 0]; }
render { size: [64, 48]; background: [0, 0, 0]; }
scene sphere(1).translate([2000, 0, 0]);
SDF
if "$SDFC" "$TMP/far.sdf" -o "$TMP/far.png" --quiet 2>"$TMP/err" &&
    n=$(python3 -c '
import sys; sys.path.insert(0, "tests")
from imgdiff import read_png
w, h, rows = read_png(sys.argv[1])
print(sum(1 for j in range(h) for i in range(w) if max(rows[j][i]) > 0))' "$TMP/far.png") &&
    [ "$n" -gt 200 ]; then
    ok "a sphere 2000 from the origin renders ($n pixels)"
else
    bad "a sphere 2000 from the origin renders: ${n:-no image} pixels; $(head -n 1 "$TMP/err")"
fi

# 3. the broken-bound warning
cat > "$TMP/bad.sdf" <<'SDF'
camera { from: [0, 1, 5]; at: [0, 0, 0]; }
render { size: [64, 48]; }
let wavy = sdf(p) { return p.y - 0.5 * sin(4.0 * p.x); };
scene wavy;
SDF
"$SDFC" "$TMP/bad.sdf" -o "$TMP/bad.png" --quiet 2>"$TMP/err"
st=$?
if [ $st -eq 0 ] && grep -q "bad.sdf:3:12: warning: the field broke its Lipschitz bound" "$TMP/err"; then
    ok "a field beyond its bound warns at its line"
else
    bad "a field beyond its bound warns at its line (exit $st): $(head -n 1 "$TMP/err")"
fi
sed 's/};$/}.lipschitz(2.5);/' "$TMP/bad.sdf" > "$TMP/good.sdf"
"$SDFC" "$TMP/good.sdf" -o "$TMP/good.png" --quiet 2>"$TMP/err"
st=$?
if [ $st -eq 0 ] && [ ! -s "$TMP/err" ]; then
    ok "the same field with its true bound renders without a warning"
else
    bad "the same field with its true bound (exit $st): $(head -n 1 "$TMP/err")"
fi

summary silhouettes
