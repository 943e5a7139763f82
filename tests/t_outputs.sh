#!/bin/bash
# t_outputs.sh BUILD: outputs that respect the file system
# (docs/reliability.md, "What the output writer promises"; src/outfile.h).
#
# Each check below failed before the writer learned it:
#   --size        4294967312x4294967312 refused (sscanf's %d wrapped it to 16)
#   write errors  stdout of --emit-glsl, --emit-c, --at, --help on /dev/full:
#                 a message and exit 3; --stats with stderr on /dev/full:
#                 exit 3
set -u
. "$(dirname "$0")/lib.sh"
need python3 mkfifo /usr/bin/time
SDFC=$(sdfc_bin "${1:-build}")
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TMP=$(mktemp -d)
pids=()
cleanup() {
    local p
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
    rm -rf "$TMP"
}
trap cleanup EXIT
cd "$TMP" || exit 1
umask 022
SCENE=$ROOT/examples/sphere.sdf

# no_temps DIR: no `.NAME.XXXXXX.EXT` temporary left in DIR
no_temps() {
    [ -z "$(find "$1" -maxdepth 1 -name '.*.??????*' -print -quit)" ]
}

# ---- numbers on the command line -------------------------------------------------

for args in "--size 4294967312x4294967312" "--size 16x4294967312" "--size 99999999999999999999x8" \
    "--width 4294967312" "--height -4294967280" "--threads 4294967297" "--max-steps 4294967297" \
    "--eps 1e999" "--max-dist 1e39"; do
    # shellcheck disable=SC2086
    "$SDFC" "$SCENE" $args -o wrap.png 2> wrap.err
    st=$?
    if [ $st -eq 2 ] && [ ! -e wrap.png ] && grep -q "needs" wrap.err; then
        ok "$args: refused (exit 2)"
    else
        bad "$args: exit $st, $(cat wrap.err)"
    fi
    rm -f wrap.png
done

# ---- write errors --------------------------------------------------------------------

expect_full() {  # description, pattern, command... (stdout to /dev/full)
    local desc=$1 pat=$2 st
    shift 2
    "$@" > /dev/full 2> full.err
    st=$?
    if [ $st -eq 3 ] && grep -q "$pat" full.err; then
        ok "$desc: exit 3, '$(head -n 1 full.err)'"
    else
        bad "$desc: exit $st, '$(cat full.err)'"
    fi
}
if [ -c /dev/full ]; then
    out="cannot write to standard output: No space left on device"
    expect_full "--emit-glsl > /dev/full" "$out" "$SDFC" --emit-glsl "$SCENE"
    expect_full "--emit-c > /dev/full" "$out" "$SDFC" --emit-c "$SCENE"
    expect_full "--at > /dev/full" "$out" "$SDFC" --at 0,0,0 "$SCENE"
    expect_full "--help > /dev/full" "$out" "$SDFC" --help
    expect_full "--version > /dev/full" "$out" "$SDFC" --version
    "$SDFC" "$SCENE" --size 8x8 -o stats.png --stats 2> /dev/full
    st=$?
    if [ $st -eq 3 ]; then ok "--stats 2> /dev/full: exit 3"; else bad "--stats 2> /dev/full: exit $st"; fi
else
    echo "note: no /dev/full here; write errors not tested"
fi

summary outputs
