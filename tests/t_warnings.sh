#!/bin/bash
# t_warnings.sh BUILD_DIR: the -W options and where warnings appear
# (docs/cli.md "Warnings").
#
#   1. tests/errors/warn_all.sdf, a scene with every warning once, under
#      --check: each on by default; -Wno-NAME turns NAME off and no other;
#      -WNAME (and -Wall) after it turns it on again; -Werror makes the exit
#      status 1; -Werror=NAME makes NAME an error and no other; -w silences
#      all, -Werror included; an unknown name is a usage error; -W N is
#      still --width;
#   2. the other commands: render, --emit-glsl and --at give the source's
#      warnings, render and --emit-glsl the scene's, --at not those;
#      -Werror stops a render before it writes;
#   3. no example or test scene (examples/, tests/scenes/, tests/hard/)
#      warns: --check -Werror exits 0 and prints nothing (the same command
#      on warn_all.sdf must fail, or the loop would prove nothing).
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc

temp_dir TMP
all=tests/errors/warn_all.sdf
names=(int-division broadcast empty-shape gradient)
ast_names=(int-division broadcast)          # found before the scene is built

# run ARGS...: sdfc ARGS, stderr in $TMP/err, status in $st
run() { "$SDFC" "$@" >"$TMP/out" 2>"$TMP/err" </dev/null; st=$?; }
# tagged NAME: a warning line of NAME; tagged_error NAME: an error line of it
tagged() { grep -q "^[^ ].*: warning: .* \[-W$1\]\$" "$TMP/err"; }
tagged_error() { grep -q "^[^ ].*: error: .* \[-Werror=$1\]\$" "$TMP/err"; }

# 1. the options on warn_all.sdf
run --check "$all"
missing=""
for n in "${names[@]}"; do tagged "$n" || missing+=" $n"; done
if [ $st -eq 0 ] && [ -z "$missing" ]; then
    ok "every warning by default, exit 0"
else
    bad "every warning by default: exit $st, missing:${missing:- none}"
    head -n 20 "$TMP/err"
fi

for n in "${names[@]}"; do
    run -Wno-"$n" --check "$all"
    others=""
    for m in "${names[@]}"; do [ "$m" = "$n" ] || tagged "$m" || others+=" $m"; done
    if [ $st -eq 0 ] && ! grep -q "\[-W$n\]" "$TMP/err" && [ -z "$others" ]; then
        ok "-Wno-$n silences $n only"
    else
        bad "-Wno-$n: exit $st; still there: $(grep -c "\[-W$n\]" "$TMP/err"); others missing:${others:- none}"
    fi
    run -Wno-"$n" -W"$n" --check "$all"
    if [ $st -eq 0 ] && tagged "$n"; then ok "-W$n after -Wno-$n turns it on"; else bad "-W$n after -Wno-$n: exit $st"; fi
done
run -Wno-broadcast -Wno-gradient -Wall --check "$all"
if [ $st -eq 0 ] && tagged broadcast && tagged gradient; then ok "-Wall turns them on again"; else bad "-Wall: exit $st"; fi

run -Werror --check "$all"
if [ $st -eq 1 ] && tagged_error int-division && tagged_error broadcast && ! grep -q ': warning: ' "$TMP/err"; then
    ok "-Werror: the warnings are errors, exit 1"
else
    bad "-Werror: exit $st"
    head -n 20 "$TMP/err"
fi

for n in "${names[@]}"; do
    run -Werror="$n" --check "$all"
    # the others stay warnings: the source's always (they come first), the
    # scene's when the scene was built (an error in the source stops it)
    want_warn=()
    for m in "${ast_names[@]}"; do [ "$m" = "$n" ] || want_warn+=("$m"); done
    case " ${ast_names[*]} " in
        *" $n "*) ;;
        *) for m in "${names[@]}"; do [ "$m" = "$n" ] && continue
               case " ${ast_names[*]} " in *" $m "*) ;; *) want_warn+=("$m") ;; esac
           done ;;
    esac
    missing=""
    for m in "${want_warn[@]}"; do tagged "$m" || missing+=" $m"; done
    n_errors=$(grep -c ': error: ' "$TMP/err")
    if [ $st -eq 1 ] && tagged_error "$n" && [ "$n_errors" -eq 1 ] && [ -z "$missing" ]; then
        ok "-Werror=$n: $n alone is an error, exit 1"
    else
        bad "-Werror=$n: exit $st, $n_errors errors, warnings missing:${missing:- none}"
        grep -v '^ ' "$TMP/err" | head -n 10
    fi
done

run -w --check "$all"
if [ $st -eq 0 ] && [ ! -s "$TMP/err" ]; then ok "-w: no warning"; else bad "-w: exit $st: $(head -n 1 "$TMP/err")"; fi
run -w -Werror --check "$all"
if [ $st -eq 0 ] && [ ! -s "$TMP/err" ]; then ok "-w -Werror: nothing to be an error"; else bad "-w -Werror: exit $st"; fi

expect_status "-Wnope is a usage error" 2 "unknown warning 'nope'" "$SDFC" -Wnope --check "$all"
expect_status "-Wno-nope too, with the nearest name" 2 "unknown warning 'brodcast'; did you mean 'broadcast'" \
    "$SDFC" -Wno-brodcast --check "$all"
expect_status "-W N is still --width" 0 "" "$SDFC" -W 32 -H 24 examples/sphere.sdf -o "$TMP/w.png"

# 2. the other commands
run "$all" -o "$TMP/all.png" --size 32x24
if [ $st -eq 0 ] && [ -s "$TMP/all.png" ] && tagged int-division && tagged empty-shape; then
    ok "render: the source's and the scene's warnings, and the image"
else
    bad "render: exit $st"
    head -n 10 "$TMP/err"
fi
rm -f "$TMP/all.png"
run -Werror=empty-shape "$all" -o "$TMP/all.png" --size 32x24
if [ $st -eq 1 ] && tagged_error empty-shape && [ ! -e "$TMP/all.png" ]; then
    ok "render -Werror=empty-shape: exit 1, no image"
else
    bad "render -Werror=empty-shape: exit $st, image: $(ls "$TMP")"
fi
run --emit-glsl "$all"
if [ $st -eq 0 ] && tagged broadcast && tagged empty-shape && grep -q 'float sdf(vec3 p)' "$TMP/out"; then
    ok "--emit-glsl: the warnings on stderr, the GLSL on stdout"
else
    bad "--emit-glsl: exit $st"
fi
run -Werror --emit-glsl "$all"
if [ $st -eq 1 ] && [ ! -s "$TMP/out" ]; then ok "--emit-glsl -Werror: exit 1, no GLSL"; else bad "--emit-glsl -Werror: exit $st"; fi
run --at 0,0,0 "$all"
if [ $st -eq 0 ] && tagged int-division && ! grep -q 'empty-shape\|gradient' "$TMP/err" &&
   [ "$(cat "$TMP/out")" = "0" ]; then
    ok "--at: the source's warnings only, and the distance"
else
    bad "--at: exit $st, out '$(cat "$TMP/out")'"
    head -n 6 "$TMP/err"
fi

# 3. no example or test scene warns
run -Werror --check "$all"
if [ $st -ne 1 ]; then
    bad "--check -Werror does not fail on warn_all.sdf: the scan below would prove nothing"
fi
for f in examples/*.sdf tests/scenes/*.sdf tests/hard/*.sdf; do
    run -Werror --check "$f"
    if [ $st -eq 0 ] && [ ! -s "$TMP/err" ]; then
        ok "no warning: $f"
    else
        bad "$f warns (exit $st):"
        grep -v '^ ' "$TMP/err" | head -n 4
    fi
done

summary warnings
