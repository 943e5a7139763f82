#!/bin/bash
# t_accuracy.sh BUILD: `sdfc --accuracy` tells the truth (docs/accuracy.md).
#
#   1. closed forms: a sphere seen with a wide cone and no refinement
#      (render { eps: 2; refine: 0; }), at 96x72.  Here, in double: which
#      pixels' centre rays meet the sphere (the ray-sphere quadratic) and
#      the exact depth; the render's hit/miss and depth of every pixel come
#      from the REPL's `march`, the same marcher and settings.  The default
#      row's wrong_pct and depth_p99_px must match these to a pixel's worth
#      and to 2% (they are measured against the reference, not the closed
#      form, so not to the digit);
#   2. a deliberately bad setting (eps 50, max_steps 4) reports large errors;
#   3. two runs give the same table, time_ms aside;
#   4. CSV has exactly the documented header; JSON parses;
#   5. errors: a scene with an error is reported at its line (exit 1), an
#      unknown knob or value is a usage error (exit 2), and --plot writes
#      nothing when the run fails.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
need python3
temp_dir TMP

cat > "$TMP/ball.sdf" <<'SDF'
camera { from: [0.4, 0.3, 4]; at: [0, 0, 0]; fov: 40; }
render { size: [96, 72]; eps: 2; refine: 0; }
scene sphere(1);
SDF
if ! "$SDFC" --accuracy "$TMP/ball.sdf" --knob eps=2 --format csv >"$TMP/ball.csv" 2>"$TMP/err"; then
    bad "--accuracy runs: $(head -n 1 "$TMP/err")"
fi
python3 - "$SDFC" "$TMP/ball.sdf" "$TMP/ball.csv" >"$TMP/cf.out" 2>&1 <<'PY'
import csv, math, subprocess, sys
sdfc, scene, table = sys.argv[1:4]
W, H, fov = 96, 72, 40.0
o = (0.4, 0.3, 4.0); at = (0.0, 0.0, 0.0)
def sub(a, b): return [a[i] - b[i] for i in range(3)]
def dot(a, b): return sum(a[i] * b[i] for i in range(3))
def nrm(a):
    l = math.sqrt(dot(a, a)); return [x / l for x in a]
def cross(a, b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
f = nrm(sub(at, o)); r = nrm(cross(f, [0, 1, 0])); u = cross(r, f)
tf = math.tan(math.radians(fov / 2)); foot = 2 * tf / H
dirs, exact = [], []
for j in range(H):
    for i in range(W):
        x = (2 * (i + 0.5) / W - 1) * (W / H) * tf
        y = (1 - 2 * (j + 0.5) / H) * tf
        d = nrm([f[k] + x * r[k] + y * u[k] for k in range(3)])
        dirs.append(d)
        b = dot(o, d); c = dot(o, o) - 1.0; disc = b * b - c
        exact.append(-b - math.sqrt(disc) if disc >= 0 else None)
lines = "".join("march([%.9g, %.9g, %.9g], [%.9g, %.9g, %.9g])\n" % (o[0], o[1], o[2], d[0], d[1], d[2])
                for d in dirs)
out = subprocess.run([sdfc, "--repl", scene], input=lines, capture_output=True, text=True).stdout.split("\n")
got = []
for line in out[:len(dirs)]:
    if line.startswith("hit t="):
        got.append(float(line.split()[1][2:]))
    elif line.startswith("miss"):
        got.append(None)
    else:
        print("unexpected REPL line:", line); sys.exit(1)
wrong = sum(1 for e, g in zip(exact, got) if (e is None) != (g is None))
errs = sorted(abs(g - e) / (foot * e) for e, g in zip(exact, got) if e is not None and g is not None)
p99 = errs[max((len(errs) * 99 + 99) // 100, 1) - 1]
row = next(rw for rw in csv.DictReader(open(table)) if rw["knob"] == "default")
rep_wrong, rep_depth = float(row["wrong_pct"]), float(row["depth_p99_px"])
exact_wrong = 100.0 * wrong / (W * H)
print("exact: wrong %.3f%% depth_p99 %.4g px; --accuracy: wrong %.3f%% depth_p99 %.4g px"
      % (exact_wrong, p99, rep_wrong, rep_depth))
one_pixel = 100.0 / (W * H)
ok = abs(rep_wrong - exact_wrong) <= one_pixel + 1e-9 and abs(rep_depth - p99) <= 0.02 * p99 + 1e-4
ok = ok and exact_wrong > 0.5 and p99 > 0.1    # the setting is bad enough to measure
sys.exit(0 if ok else 1)
PY
if [ $? -eq 0 ]; then ok "closed form: $(tail -n 1 "$TMP/cf.out")"; else bad "closed form: $(tail -n 2 "$TMP/cf.out")"; fi

# 2. a bad setting
if "$SDFC" --accuracy examples/smooth.sdf --size 96x72 --knob eps=50 --knob max_steps=4 --format csv \
    >"$TMP/bad.csv" 2>"$TMP/err" &&
    python3 - "$TMP/bad.csv" <<'PY'
import csv, sys
rows = {r["knob"]: r for r in csv.DictReader(open(sys.argv[1]))}
e, m = rows["eps"], rows["max_steps"]
print("eps 50: color_p99 %s, wrong %s%%; max_steps 4: stuck %s%%, wrong %s%%" %
      (e["color_p99"], e["wrong_pct"], m["stuck_pct"], m["wrong_pct"]))
sys.exit(0 if float(e["color_p99"]) > 30 and float(m["stuck_pct"]) > 10 and float(m["wrong_pct"]) > 5 else 1)
PY
then ok "bad settings report large errors"; else bad "bad settings report large errors"; fi

# 3. same table twice, time_ms aside
"$SDFC" --accuracy "$TMP/ball.sdf" --knob eps=1,0.5 --knob normals=central,dual --format csv >"$TMP/a.csv" 2>/dev/null
"$SDFC" --accuracy "$TMP/ball.sdf" --knob eps=1,0.5 --knob normals=central,dual --format csv >"$TMP/b.csv" 2>/dev/null
if cmp -s <(cut -d, -f1,2,4- "$TMP/a.csv") <(cut -d, -f1,2,4- "$TMP/b.csv") && [ -s "$TMP/a.csv" ]; then
    ok "two runs give the same table"
else
    bad "two runs give the same table"
fi

# 4. formats
hdr=$(head -n 1 "$TMP/a.csv")
want="knob,value,time_ms,evals_per_px,stuck_pct,wrong_pct,depth_p99_px,normal_p99_deg,color_p99"
if [ "$hdr" = "$want" ] && [ "$(wc -l <"$TMP/a.csv")" -eq 6 ]; then ok "CSV header and rows"; else bad "CSV header: '$hdr'"; fi
if "$SDFC" --accuracy "$TMP/ball.sdf" --knob relax=1,1.5 --format json 2>/dev/null |
    python3 -c 'import json, sys; r = json.load(sys.stdin); assert [x["knob"] for x in r] == ["default", "relax", "relax"]'; then
    ok "JSON parses, one object per row"
else
    bad "JSON"
fi

# 5. errors
printf 'scene sphere(1)\n  | boxx([1, 1, 1]);\n' >"$TMP/err.sdf"
"$SDFC" --accuracy "$TMP/err.sdf" --plot "$TMP/plots1" >"$TMP/out" 2>"$TMP/err"
st=$?
if [ $st -eq 1 ] && grep -q "err.sdf:2:5: error" "$TMP/err" && [ ! -e "$TMP/plots1" ] && [ ! -s "$TMP/out" ]; then
    ok "a scene error is located, exit 1, nothing written"
else
    bad "a scene error (exit $st): $(head -n 1 "$TMP/err")"
fi
"$SDFC" --accuracy "$TMP/ball.sdf" --knob epsilon=1 >/dev/null 2>"$TMP/err"
st=$?
if [ $st -eq 2 ] && grep -q "unknown knob 'epsilon'" "$TMP/err"; then ok "unknown knob: exit 2"; else bad "unknown knob (exit $st)"; fi
"$SDFC" --accuracy "$TMP/ball.sdf" --knob normals=sobel >/dev/null 2>"$TMP/err"
st=$?
if [ $st -eq 2 ] && grep -q "knob normals: 'sobel'" "$TMP/err"; then ok "bad knob value: exit 2"; else bad "bad knob value (exit $st)"; fi

summary accuracy
