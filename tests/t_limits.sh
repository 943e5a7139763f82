#!/bin/sh
# t_limits.sh BUILD: big scenes stay within the resource limits and give
# results, not crashes: a union of thousands of shapes (a chain that deep
# for the evaluator), a long `|` chain, and loop unrolling past its budget
# (a diagnostic, exit 1).
set -u
BUILD=${1:-build}
SDFC="$BUILD/sdfc"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
pass=0
fail=0
expect() {  # description, expected output, command...
    desc=$1 want=$2
    shift 2
    got=$("$@" 2>&1)
    if [ "$got" = "$want" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $desc: got '$got', want '$want'"; fi
}
gen_union() {  # n: union(...) of n small spheres along x
    awk -v n="$1" 'BEGIN { printf "scene union("; for (i = 0; i < n; i++) printf "%ssphere(0.1).translate([%d, 0, 0])", i ? ", " : "", i; print ");" }'
}
gen_chain() {  # n: s0 | s1 | ... as one expression
    awk -v n="$1" 'BEGIN { printf "scene "; for (i = 0; i < n; i++) printf "%ssphere(0.1).translate([%d, 0, 0])", i ? " | " : "", i; print ";" }'
}
gen_union 3000 > "$TMP/u.sdf"
expect "union of 3000 shapes" "-0.100000001
0.400000006" "$SDFC" --at 0,0,0 --at 2999,0.5,0 "$TMP/u.sdf"
gen_chain 900 > "$TMP/c.sdf"
expect "a | chain of 900 shapes" "-0.100000001" "$SDFC" --at 899,0,0 "$TMP/c.sdf"
cat > "$TMP/loop.sdf" <<'SDF'
fn f(p: vec3) -> float { var a = 0.0; for i in 0..2000000 { a = a + p.x; } return a; }
scene sdf(p) { return f(p); };
SDF
"$SDFC" --check "$TMP/loop.sdf" > "$TMP/loop.out" 2>&1
st=$?
if [ $st -eq 1 ] && grep -q "error: loops unroll to more than" "$TMP/loop.out"; then
    pass=$((pass + 1))
else
    fail=$((fail + 1)); echo "FAIL loop budget: exit $st"; cat "$TMP/loop.out"
fi
echo "limits: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
