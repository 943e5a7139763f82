#!/bin/bash
# t_limits.sh BUILD: big scenes stay within the resource limits and give
# results, not crashes: a union of thousands of shapes (a chain that deep
# for the evaluator), a long `|` chain, loop unrolling past its budget (a
# diagnostic, exit 1), a field with more live values than 16-bit registers
# could number (the right sum) and one past the register limit (a
# diagnostic), and the bounds of a scene far from the origin.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
temp_dir TMP
gen_union() {  # n: union(...) of n small spheres along x
    awk -v n="$1" 'BEGIN { printf "scene union("; for (i = 0; i < n; i++) printf "%ssphere(0.1).translate([%d, 0, 0])", i ? ", " : "", i; print ");" }'
}
gen_chain() {  # n: s0 | s1 | ... as one expression
    awk -v n="$1" 'BEGIN { printf "scene "; for (i = 0; i < n; i++) printf "%ssphere(0.1).translate([%d, 0, 0])", i ? " | " : "", i; print ";" }'
}
gen_union 3000 > "$TMP/u.sdf"
expect_output "union of 3000 shapes" "-0.100000001
0.400000006" "$SDFC" --at 0,0,0 --at 2999,0.5,0 "$TMP/u.sdf"
gen_chain 900 > "$TMP/c.sdf"
expect_output "a | chain of 900 shapes" "-0.100000001" "$SDFC" --at 899,0,0 "$TMP/c.sdf"
cat > "$TMP/loop.sdf" <<'SDF'
fn f(p: vec3) -> float { var a = 0.0; for i in 0..2000000 { a = a + p.x; } return a; }
scene sdf(p) { return f(p); };
SDF
expect_status "loop budget" 1 "error: loops unroll to more than" "$SDFC" --check "$TMP/loop.sdf"
# Registers are 32-bit: n distinct terms, computed by one loop and summed
# again backwards by another, are all live at once.  66,000 of them need
# more registers than 16 bits number (they once aliased and gave a wrong
# sum); the expected value is the same float32 arithmetic in Python.
gen_terms() {  # n
    cat <<SDF
// $1 distinct terms, all live between the two loops
fn f(p: vec3) -> float {
    var a = 0.0;
    for i in 0..$1 { a = a + sqrt(p.x + float(i)); }
    var b = 0.0;
    for i in 0..$1 { b = b + sqrt(p.x + float($(($1 - 1)) - i)); }
    return a + b;
}
scene sdf(p) { return f(p); };
SDF
}
gen_terms 66000 > "$TMP/terms.sdf"
want=$(python3 - <<'PY'
import math, struct
f = lambda v: struct.unpack('f', struct.pack('f', v))[0]   # round to float32
n, x = 66000, f(0.5)
a = b = 0.0
for i in range(n):
    a = f(a + f(math.sqrt(f(x + i))))
for i in range(n):
    b = f(b + f(math.sqrt(f(x + (n - 1 - i)))))
print('%.9g' % f(a + b))
PY
)
expect_output "66,000 live terms (more registers than 16 bits)" "$want" "$SDFC" --at 0.5,0,0 "$TMP/terms.sdf"
# Past TAPE_MAX_REGS (131,072) registers: a diagnostic at the scene
# statement (line 9 of gen_terms), exit 1, never a wrong distance.
gen_terms 132000 > "$TMP/regs.sdf"
expect_status "register limit" 1 \
    "^$TMP/regs.sdf:9:1: error: the field needs 1320[0-9][0-9] live registers at once; the limit is 131072\$" \
    "$SDFC" --at 0.5,0,0 "$TMP/regs.sdf"
check "register limit: one error" [ "$(grep -c 'error:' <<<"$output")" -eq 1 ]
# A scene far from the origin gets bounds around it (they were [-1, 1]^3,
# which clipped the sphere away): the GLSL snippet's bounds hint.
printf 'camera { from: [2000, 0, 6]; at: [2000, 0, 0]; }\nscene sphere(1).translate([2000, 0, 0]);\n' > "$TMP/far.sdf"
hint=$("$SDFC" --emit-glsl "$TMP/far.sdf" | grep '^// bounds:')
if echo "$hint" | awk '{ gsub(/[][,]/, " "); if ($3 < 1999 && $3 > 1998 && $7 > 2001 && $7 < 2002) ok = 1 } END { exit !ok }'; then
    ok "far scene bounds: '$hint'"
else
    bad "far scene bounds: '$hint'"
fi
summary limits
