#!/bin/bash
# t_hostile.sh BUILD: scenes written to hurt end within their budgets
# (docs/reliability.md): each gives a located diagnostic or the right
# answer, exit 1 at a limit, never a hang, a crash or the OOM killer.
#
# Every run here is also bounded from outside (timeout) and, where a
# runaway would eat memory, by --limit-memory, so that a regression fails
# this test instead of the machine.  Timeouts are generous: they catch
# hangs, they do not measure speed.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
temp_dir TMP
T=60                                   # seconds before a run counts as hung
[ "${SDFC_SANITIZE:-0}" = 1 ] && T=240

# run NAME ARGS...: runs sdfc with a timeout; output in $TMP/NAME.out, status in $st
run() {
    local name=$1
    shift
    timeout "$T" "$SDFC" "$@" > "$TMP/$name.out" 2>&1
    st=$?
}

# run_status NAME STATUS REGEX: the run's status and one line matching REGEX
run_status() {
    if [ "$st" -eq "$2" ] && grep -Eq -- "$3" "$TMP/$1.out"; then
        ok "$1"
    else
        bad "$1: exit $st, want $2 and /$3/"
        head -c 2000 "$TMP/$1.out"
    fi
}

# run_gives NAME TEXT: exit 0 and exactly TEXT
run_gives() {
    if [ "$st" -eq 0 ] && [ "$(cat "$TMP/$1.out")" = "$2" ]; then
        ok "$1"
    else
        bad "$1: exit $st, want '$2', got:"
        head -c 2000 "$TMP/$1.out"
    fi
}

# ---- work that doubles each level: a budget, located at the user's line ----
awk 'BEGIN { print "let s0 = sphere(1);"
             for (i = 1; i <= 40; i++) printf "let s%d = s%d | s%d;\n", i, i - 1, i - 1
             print "scene s40;" }' > "$TMP/share.sdf"
run share_lets --limit-memory 1000 --check "$TMP/share.sdf"
run_status share_lets 1 "^$TMP/share.sdf:[0-9]+:[0-9]+: error: the scene takes more than 10000000 steps to evaluate \(the limit; --limit-work N raises it\)"
awk 'BEGIN { print "fn f0(p: vec3) -> float { return length(p) - 1.0; }"
             for (i = 1; i <= 40; i++) printf "fn f%d(p: vec3) -> float { return min(f%d(p), f%d(p)); }\n", i, i - 1, i - 1
             print "scene sdf(p) { return f40(p); };" }' > "$TMP/share_fn.sdf"
run share_fns --limit-memory 1000 --at 0,0,0 "$TMP/share_fn.sdf"
run_status share_fns 1 "^$TMP/share_fn.sdf:[0-9]+:[0-9]+: error: the scene takes more than 10000000 steps"
run work_option --limit-work 1000 --check examples/primitives.sdf
run_status work_option 1 "^examples/primitives.sdf:[0-9]+:[0-9]+: error: the scene takes more than 1000 steps"
# and a budget a real scene never reaches: the 1000-sphere scene of the bench
bash tests/bench/spheres.sh 1000 > "$TMP/s1000.sdf"
run real_scene --limit-work 100000 --at 0,0,0 "$TMP/s1000.sdf"
if [ "$st" -eq 0 ]; then ok "1000 spheres within a hundredth of the work budget"; else bad "1000 spheres: exit $st"; cat "$TMP/real_scene.out"; fi

# ---- depth, checked where each shape is made -------------------------------
cat > "$TMP/million.sdf" <<'SDF'
fn build() -> shape { var s = sphere(0.1); for i in 0..1000000 { s = s | sphere(0.1).translate([i, 0, 0]); } return s; }
scene build();
SDF
run million --limit-memory 500 --check "$TMP/million.sdf"
run_status million 1 "^$TMP/million.sdf:1:72: error: shapes nested deeper than 20000 \(the limit; --limit-depth N raises it\)"
run depth_option --limit-depth 50 --check "$TMP/million.sdf"
run_status depth_option 1 "^$TMP/million.sdf:1:72: error: shapes nested deeper than 50 "

# ---- the other evaluation limits, each reached --------------------------------
run nodes_option --limit-nodes 100 --check examples/primitives.sdf
run_status nodes_option 1 "^examples/primitives.sdf:[0-9]+:[0-9]+: error: scene too large: more than 100 operations after inlining \(the limit; --limit-nodes N raises it\)"
cat > "$TMP/spin.sdf" <<'SDF'
fn f(p: vec3) -> float { for i in 0..2000000 { } return length(p) - 1.0; }
scene sdf(p) { return f(p); };
SDF
run iterations --check "$TMP/spin.sdf"
run_status iterations 1 "^$TMP/spin.sdf:1:26: error: loops unroll to more than 1000000 iterations \(the limit; --limit-iterations N raises it\)"
run iterations_raised --limit-iterations 3000000 --at 0,0,0 "$TMP/spin.sdf"
run_gives iterations_raised "-1"

# ---- integer loop counters ----------------------------------------------------
printf 'fn f(p: vec3) -> float { var a = 0.0; for i in 16777216..16777218 { a = a + 1.0; } return length(p) - a; }\nscene sdf(p) { return f(p); };\n' > "$TMP/big_counter.sdf"
run big_counter --at 0,0,0 "$TMP/big_counter.sdf"
run_status big_counter 1 "^$TMP/big_counter.sdf:1:39: error: loop counters must stay within -16777216..16777216"
printf 'fn f(p: vec3) -> float { var a = 0.0; for i in 16777214..16777216 { a = a + float(i) - 16777213.0; } return length(p) - a; }\nscene sdf(p) { return f(p); };\n' > "$TMP/top_counter.sdf"
run top_counter --at 0,0,0 "$TMP/top_counter.sdf"
run_gives top_counter "-3"

# ---- a linear front end: 200,000 lets -------------------------------------------
awk 'BEGIN { for (i = 0; i < 200000; i++) printf "let v%d = %d;\n", i, i
             print "scene sphere(v199999 - 199998);" }' > "$TMP/lets.sdf"
run lets --limit-time "$T" --at 0,0,0 "$TMP/lets.sdf"
run_gives lets "-1"
awk 'BEGIN { print "fn f0(x: float) -> float { return x; }"
             for (i = 1; i < 19000; i++) printf "fn f%d(x: float) -> float { return f%d(x) + 1.0; }\n", i, i - 1
             print "scene sdf(p) { return length(p) - f18999(0.0); };" }' > "$TMP/calls.sdf"
run calls --limit-time "$T" --at 0,0,0 "$TMP/calls.sdf"
run_gives calls "-18999"

# ---- the REPL evaluates on the same deep stack ------------------------------------
printf ':load %s\nd(0, 0, 0)\n' "$TMP/calls.sdf" > "$TMP/repl_calls.in"
run repl_calls --repl < "$TMP/repl_calls.in"
run_gives repl_calls "loaded $TMP/calls.sdf
-18999"
cat > "$TMP/loop_union.sdf" <<'SDF'
fn build() -> shape { var s = sphere(0.1); for i in 1..5000 { s = s | sphere(0.1).translate([i, 0, 0]); } return s; }
scene build();
SDF
printf 'd(4999, 0.5, 0)\n' > "$TMP/repl_union.in"
run repl_union --repl "$TMP/loop_union.sdf" < "$TMP/repl_union.in"
run_gives repl_union "0.400000006"

# ---- REPL: an import's lets, a NUL in a line ------------------------------------
printf 'import "noise";\nscene sdf(p) { return noise3(p); };\n' > "$TMP/noise.sdf"
want=$("$SDFC" --at 1,2,3 "$TMP/noise.sdf")
printf 'import "noise";\nnoise3([1, 2, 3])\n' > "$TMP/repl_import.in"
run repl_import --repl < "$TMP/repl_import.in"
run_gives repl_import "imported \"noise\"
$want"
printf 'let a = 1;\0 let b = 2;\nlet c = 3;\n' > "$TMP/repl_nul.in"
run repl_nul --repl < "$TMP/repl_nul.in"
# the line is an error, so the script exits 1 (docs/repl.md "Exit status")
run_status repl_nul 1 "^error: column 11: a NUL byte in the input line \\(is this a text file\\?\\); the line is skipped$"
run_status repl_nul 1 "^c = 3$"

# ---- input caps: /dev/zero, big files, non-regular imports ------------------------
run dev_zero --check /dev/zero
run_status dev_zero 1 "^/dev/zero:1:1: error: unexpected character '\\\\x00'"
printf ':load /dev/zero\n1 + 1\n' > "$TMP/repl_zero.in"
run repl_zero --repl < "$TMP/repl_zero.in"
run_status repl_zero 1 "^2$"           # the session goes on; the failed :load makes it 1
ln -s /dev/zero "$TMP/zero.sdf"
printf 'import "zero";\nscene sphere(1);\n' > "$TMP/import_zero.sdf"
run import_zero --check "$TMP/import_zero.sdf"
run_status import_zero 1 "^$TMP/import_zero.sdf:1:8: error: cannot import 'zero': not a regular file"
head -c 2200000 /dev/zero | tr '\0' ' ' > "$TMP/big.sdf"
echo 'scene sphere(1);' >> "$TMP/big.sdf"
run input_limit --limit-input 2 --check "$TMP/big.sdf"
run_status input_limit 3 "cannot read '$TMP/big.sdf': larger than 2 MB \(the limit; --limit-input MB raises it\)"
run input_raised --limit-input 3 --at 0,0,0 "$TMP/big.sdf"
run_gives input_raised "-1"

# ---- a huge import name: a short message ----------------------------------------
python3 -c "print('import \"' + 'a' * 50000000 + '\";'); print('scene sphere(1);')" > "$TMP/long.sdf"
run long_import --check "$TMP/long.sdf"
bytes=$(wc -c < "$TMP/long_import.out")
if [ "$st" -eq 1 ] && [ "$bytes" -lt 2000 ] && grep -q "bytes cut" "$TMP/long_import.out"; then
    ok "50 MB import name: $bytes bytes of diagnostics"
else
    bad "50 MB import name: exit $st, $bytes bytes"
fi

# ---- --sandbox ------------------------------------------------------------------
mkdir -p "$TMP/box/sub"
ln -s /etc/passwd "$TMP/box/passwd.sdf"
echo 'let r = 1;' > "$TMP/box/sub/m.sdf"
echo 'let r = 2;' > "$TMP/outside.sdf"
printf 'import "passwd";\nscene sphere(1);\n' > "$TMP/box/a.sdf"
printf 'import "../outside";\nscene sphere(r);\n' > "$TMP/box/b.sdf"
printf 'import "sub/m";\nimport "noise";\nscene sphere(r);\n' > "$TMP/box/c.sdf"
run sandbox_passwd --sandbox --check "$TMP/box/a.sdf"
run_status sandbox_passwd 1 "^$TMP/box/a.sdf:1:8: error: cannot import 'passwd': --sandbox allows only the stdlib and files in "
if grep -q "root:" "$TMP/sandbox_passwd.out"; then bad "sandbox quoted the refused file"; else ok "sandbox quotes nothing of the refused file"; fi
run sandbox_outside --sandbox --check "$TMP/box/b.sdf"
run_status sandbox_outside 1 "^$TMP/box/b.sdf:1:8: error: cannot import '../outside': --sandbox"
run sandbox_inside --sandbox --at 0,0,0 "$TMP/box/c.sdf"
run_gives sandbox_inside "-1"
run trusted --at 0,0,0 "$TMP/box/b.sdf"
run_gives trusted "-2"

# ---- --limit-time and --limit-memory: a whole run, nothing written ---------------------
printf 'render { size: [16384, 16384]; aa: 16; ao: 64; bounces: 16; }\nscene sphere(1) | plane([0, 1, 0], 1);\n' > "$TMP/huge.sdf"
run time_limit --limit-time 1 --quiet "$TMP/huge.sdf" -o "$TMP/huge.png"
run_status time_limit 1 "^sdfc: error: the run took longer than 1 s \(--limit-time\)$"
left=$(ls -A "$TMP" | grep -c 'huge\.png' || true)
if [ "$left" -eq 0 ]; then ok "time limit: no image, no temporary file"; else bad "time limit left $(ls -A "$TMP" | grep huge)"; fi
run memory_limit --limit-memory 20 --quiet --size 4000x4000 examples/sphere.sdf -o "$TMP/mem.png"
run_status memory_limit 1 "^sdfc: error: the run needs more than 20 MB of memory \(--limit-memory\)$"
if [ ! -e "$TMP/mem.png" ]; then ok "memory limit: no image"; else bad "memory limit wrote an image"; fi
run limit_bad --limit-work 0 --check examples/sphere.sdf
run_status limit_bad 2 "^sdfc: --limit-work needs a number from 1 to 1e\+12, found '0'"
run limit_unknown --limit-speed 3 --check examples/sphere.sdf
run_status limit_unknown 2 "^sdfc: unknown option '--limit-speed' \(the limits are listed by --help\)"
"$SDFC" --help > "$TMP/help.out"
missing=
for name in work depth nodes iterations input time memory; do
    grep -q -- "--limit-$name" "$TMP/help.out" || missing="$missing $name"
done
if [ -z "$missing" ] && grep -q -- "--sandbox" "$TMP/help.out"; then ok "--help lists every limit"; else bad "--help lacks:$missing"; fi

summary hostile
