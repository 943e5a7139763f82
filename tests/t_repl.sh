#!/bin/bash
# t_repl.sh BUILD_DIR: the REPL, scripted (stdin not a terminal).
#
#   1. golden sessions: every tests/repl/*.in through tests/repl/drive.py
#      against its .out (REPL_UPDATE=1 writes the .out files instead: then
#      read them, they are the specification);
#   2. d(p) in the REPL prints exactly what `sdfc --at` prints, for several
#      scenes and points, in both spellings d(x, y, z) and d([x, y, z]),
#      and at 300 pseudo-random points;
#   3. the prompt-less mode: one line of output per input line;
#   4. the exit status of a script: 0 without an error, 1 after one (the
#      session still runs to its end), warnings alone 0, under -Werror 1.
# Prints `N passed, M failed`; exit status 1 when something failed.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need python3
need_sdfc
TMP_IN=$(mktemp)

# 1. golden sessions
for case in tests/repl/*.in; do
    [ -e "$case" ] || continue
    if [ "${REPL_UPDATE:-0}" = 1 ]; then
        python3 tests/repl/drive.py "$SDFC" "$case" --update && echo "updated ${case%.in}.out"
        continue
    fi
    check "golden $case" python3 tests/repl/drive.py "$SDFC" "$case"
done

# 2. d(p) == sdfc --at, string for string
points=("0,0,0" "1.5,0.25,-0.75" "0.1,-0.37,2.5" "-3,4,0.001" "100,-20,7.25" "0.70710678,0.70710678,0")
for scene in examples/sphere.sdf examples/cube.sdf examples/torus.sdf examples/twist.sdf \
             examples/smooth.sdf tests/repl/basic.sdf; do
    [ -f "$scene" ] || continue
    args=() input=""
    for p in "${points[@]}"; do
        args+=(--at "$p")
        IFS=, read -r x y z <<<"$p"
        input+="d($x, $y, $z)"$'\n'"d([$x, $y, $z])"$'\n'
    done
    want=$("$SDFC" "${args[@]}" "$scene" 2>&1)
    st=$?
    if [ $st -ne 0 ]; then
        bad "sdfc --at on $scene exited $st: $want"
        continue
    fi
    got=$(printf '%s' "$input" | "$SDFC" --repl "$scene" 2>&1)
    # each --at line appears twice in the REPL's output (two spellings)
    doubled=$(printf '%s\n' "$want" | sed 'p')
    if [ -n "$want" ] && [ "$got" = "$doubled" ]; then
        ok "d(p) is --at's string on $scene"
    else
        bad "d(p) differs from --at on $scene"
        diff <(printf '%s\n' "$doubled") <(printf '%s\n' "$got") | head -20
    fi
done

# ... and at 300 pseudo-random points written with 7 to 9 digits (a
# literal folded by the REPL must round to the float strtof gives --at)
pts=$(awk 'BEGIN { srand(7); for (i = 0; i < 300; i++)
    printf "%.9g,%.8g,%.7g\n", (rand() - 0.5) * 6, (rand() - 0.5) * 4, (rand() - 0.5) * 3 }')
for scene in examples/torus.sdf examples/twist.sdf examples/user_field.sdf; do
    [ -f "$scene" ] || continue
    args=() input=""
    for p in $pts; do
        args+=(--at "$p")
        IFS=, read -r x y z <<<"$p"
        input+="d($x, $y, $z)"$'\n'
    done
    want=$("$SDFC" "${args[@]}" "$scene" 2>&1)
    got=$(printf '%s' "$input" | "$SDFC" --repl "$scene" 2>&1)
    if [ -n "$want" ] && [ "$got" = "$want" ]; then
        ok "d(p) is --at's string on $scene at random points"
    else
        bad "d(p) differs from --at on $scene at random points"
        diff <(printf '%s\n' "$want") <(printf '%s\n' "$got") | head -10
    fi
done

# 3. one result per input line, no prompt, no banner
got=$(printf '1 + 2\nlet r = 0.5;\n[1, 2, 3] * r\nnosuchname\n:type r\n' | "$SDFC" --repl 2>&1)
n=$(printf '%s\n' "$got" | wc -l)
if [ "$n" -eq 5 ] && [ "$(printf '%s\n' "$got" | head -n 1)" = 3 ]; then
    ok "plain mode: one line per input"
else
    bad "plain mode: expected 5 lines starting with 3, got:"
    printf '%s\n' "$got"
fi
case "$got" in
    *"sdf>"*) bad "plain mode printed a prompt" ;;
    *) ok "plain mode: no prompt" ;;
esac

# end of input without :quit exits 0, and so does :quit with input after it
if printf 'd(1, 0, 0)\n' | "$SDFC" --repl tests/repl/basic.sdf >/dev/null 2>&1 &&
   [ "$(printf ':quit\n1 + 1\n' | "$SDFC" --repl 2>&1)" = "" ]; then
    ok ":quit or end of input"
else
    bad ":quit or end of input"
fi

# 4. a script's exit status (docs/repl.md "Exit status")
expect_status "an error in a script: exit 1, and the session goes on" 1 '^2$' \
    "$SDFC" --repl <<<$'nosuchname\n1 + 1'
printf 'sphere(1)([2, 0, 0])\n:nosuchcommand\n' >"$TMP_IN"
expect_status "sdfc --repl < FILE: a bad command is exit 1" 1 "unknown command ':nosuchcommand'" \
    "$SDFC" --repl tests/repl/basic.sdf <"$TMP_IN"
expect_status "a scene that does not load: exit 1" 1 "not loaded: tests/repl/nosuchfile.sdf" \
    "$SDFC" --repl tests/repl/nosuchfile.sdf <<<'1 + 1'
expect_status "unfinished input at the end: exit 1" 1 "unfinished input" "$SDFC" --repl <<<'[1, 2'
expect_status "a script without an error: exit 0" 0 '^1$' "$SDFC" --repl tests/repl/basic.sdf <<<'1'
expect_status "a scene that warns: exit 0, the warning printed" 0 \
    '^warning: tests/repl/warned.sdf:3:11: integer division' "$SDFC" --repl tests/repl/warned.sdf <<<'d(0, 0, 0)'
expect_status "a scene that warns, under -Werror: not loaded, exit 1" 1 \
    '^error: tests/repl/warned.sdf:3:11: .*\[-Werror=int-division\]' \
    "$SDFC" -Werror --repl tests/repl/warned.sdf <<<'1'
rm -f "$TMP_IN"

summary
