#!/bin/bash
# t_clang.sh BUILD: the project builds with clang under its own warning
# flags (-Werror, Makefile WARN), as it does with gcc, and what clang built
# works.
#
#   1. `make CC=clang all unit` into a fresh BUILD folder of its own, with
#      the default CFLAGS: any clang warning fails the build, and the test;
#   2. the clang-built sdfc checks and probes examples/sphere.sdf (the
#      distance at the origin is -1: inside a unit sphere);
#   3. the clang-built test_tape, test_scene, test_mcode (the machine code
#      of src/mcode.c, whose encoder is bit-twiddling two compilers may
#      read differently) and test_pool pass.
#
# Without clang it skips (CI installs it: .ci/deps.sh).  The make it runs
# does not inherit the calling make's variables (make test-asan passes its
# BUILD and CFLAGS down through MAKEFLAGS), so under SDFC_SANITIZE=1 (make
# test-asan) it would build and run exactly what the plain suite did: it
# passes at once there, as t_fuzz.sh does.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
if [ "${SDFC_SANITIZE:-0}" = 1 ]; then
    echo "t_clang: passed in the plain suite (its clang build takes no flags from the sanitizer pass)"
    exit 0
fi
need clang make
temp_dir TMP

if env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL \
        make -s -j2 BUILD="$TMP/build" CC=clang all unit >"$TMP/make.log" 2>&1; then
    ok "make CC=clang all unit: no warning, no error"
else
    bad "make CC=clang all unit fails:"
    grep -E 'error|warning' "$TMP/make.log" | head -n 20
    summary t_clang
    exit 1
fi

SDFC_CLANG="$TMP/build/sdfc"
if "$SDFC_CLANG" --check examples/sphere.sdf >"$TMP/check.out" 2>&1; then
    ok "the clang-built sdfc accepts examples/sphere.sdf"
else
    bad "the clang-built sdfc --check examples/sphere.sdf: $(head -n 1 "$TMP/check.out")"
fi
d=$("$SDFC_CLANG" examples/sphere.sdf --at 0,0,0 2>&1)
if [ "$(printf '%s\n' "$d" | awk '{ print ($NF + 0 == -1) ? "yes" : "no"; exit }')" = yes ]; then
    ok "the clang-built sdfc: distance -1 at the centre of the unit sphere"
else
    bad "the clang-built sdfc --at 0,0,0 on examples/sphere.sdf said: $d"
fi

for t in test_tape test_scene test_mcode test_pool; do
    if CMOCKA_MESSAGE_OUTPUT=stdout "$TMP/build/tests/$t" >"$TMP/$t.log" 2>&1; then
        ok "the clang-built $t passes"
    else
        bad "the clang-built $t fails:"
        tail -n 15 "$TMP/$t.log"
    fi
done

summary t_clang
