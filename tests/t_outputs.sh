#!/bin/bash
# t_outputs.sh BUILD: outputs that respect the file system
# (docs/reliability.md, "What the output writer promises"; src/outfile.h).
#
# Each check below failed before the writer learned it:
#   symlinks      the link kept, its target written (text, PNG, EXR; a
#                 dangling link creates its target; a loop of links refused)
#   devices       a FIFO written in place (read back by cat), a character
#                 device (our own mknod of /dev/null's numbers, or a link to
#                 /dev/null) still a character device afterwards
#   permissions   a 0444 file refused (exit 3) and left as it was; a 0640
#                 file replaced keeps 0640
#   --size        4294967312x4294967312 refused (sscanf's %d wrapped it to 16)
#   EXR           a background of 1e38 gives finite 65504, not infinities
#                 (read back by tests/exr_stats.py, which needs no library)
#   before work   a missing folder, a directory target, a missing image
#                 plugin: refused in well under a second where the render
#                 takes many
#   write errors  stdout of --emit-glsl, --emit-c, --at, --help on /dev/full:
#                 a message and exit 3; -o to a full device the same; --stats
#                 with stderr on /dev/full: exit 3
#   signals       SIGTERM while a large EXR is being written, SIGINT while
#                 a staging copy waits for a FIFO's reader: no temporary
#                 left, the signal's exit status
#   memory        a large EXR or PNG write costs its float buffer, not a
#                 second copy (peak RSS by /usr/bin/time)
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

# ---- symlinks --------------------------------------------------------------------

"$SDFC" --emit-glsl "$SCENE" > want.glsl
ln -s real.glsl link.glsl
echo old > real.glsl
if "$SDFC" --emit-glsl "$SCENE" -o link.glsl && [ -L link.glsl ] &&
    [ "$(readlink link.glsl)" = real.glsl ] && cmp -s real.glsl want.glsl; then
    ok "--emit-glsl -o LINK: the link kept, its target written"
else
    bad "--emit-glsl -o LINK: link $(ls -l link.glsl)"
fi
mkdir sub
echo old > sub/pic.png
ln -s sub/pic.png pic.png
if "$SDFC" "$SCENE" --size 8x8 -o pic.png && [ -L pic.png ] &&
    head -c 8 sub/pic.png | od -c | grep -q 'P   N   G' && no_temps . && no_temps sub; then
    ok "-o LINK.png into another folder: the link kept, the PNG beside its target"
else
    bad "-o LINK.png: $(ls -l pic.png sub)"
fi
ln -s data.bin pic.exr               # the format follows the name given, not the target's
if "$SDFC" "$SCENE" --size 8x8 -o pic.exr && [ -L pic.exr ] &&
    python3 "$ROOT/tests/exr_stats.py" data.bin > /dev/null; then
    ok "-o LINK.exr to data.bin (dangling): the target created as EXR, the link kept"
else
    bad "-o LINK.exr: $(ls -l pic.exr data.bin 2>&1)"
fi

ln -s loop2.glsl loop1.glsl
ln -s loop1.glsl loop2.glsl
"$SDFC" --emit-glsl "$SCENE" -o loop1.glsl 2> loop.err
st=$?
if [ $st -eq 3 ] && [ -L loop1.glsl ] && [ -L loop2.glsl ] &&
    grep -q "cannot write 'loop1.glsl': Too many levels of symbolic links" loop.err; then
    ok "-o a symlink loop: refused (exit 3), the links kept"
else
    bad "-o a symlink loop: exit $st, $(cat loop.err)"
fi

# ---- FIFOs and devices ---------------------------------------------------------------

mkfifo fifo.glsl
timeout 20 cat fifo.glsl > got.glsl &
pids+=($!)
"$SDFC" --emit-glsl "$SCENE" -o fifo.glsl
st=$?
wait "${pids[-1]}"
if [ $st -eq 0 ] && [ -p fifo.glsl ] && cmp -s got.glsl want.glsl; then
    ok "--emit-glsl -o FIFO: written in place (cat read it), still a FIFO"
else
    bad "--emit-glsl -o FIFO: exit $st, $(ls -l fifo.glsl got.glsl)"
fi
for ext in png exr; do
    mkfifo "fifo.$ext"
    timeout 20 cat "fifo.$ext" > "got.$ext" &
    pids+=($!)
    "$SDFC" "$SCENE" --size 8x8 -o "fifo.$ext"
    st=$?
    wait "${pids[-1]}"
    "$SDFC" "$SCENE" --size 8x8 -o "file.$ext"
    # the EXR header holds the time it was written: compare the pixels
    if [ $ext = exr ]; then
        same() { [ "$(python3 "$ROOT/tests/exr_stats.py" "$1")" = "$(python3 "$ROOT/tests/exr_stats.py" "$2")" ]; }
    else
        same() { cmp -s "$1" "$2"; }
    fi
    if [ $st -eq 0 ] && [ -p "fifo.$ext" ] && same "got.$ext" "file.$ext"; then
        ok "-o FIFO.$ext: the image through the FIFO, still a FIFO"
    else
        bad "-o FIFO.$ext: exit $st, $(ls -l "fifo.$ext" "got.$ext")"
    fi
done
# Character devices: nodes of our own with /dev/null's and /dev/full's
# numbers where mknod is allowed, else links to them.  /dev/null and
# /dev/full are never named by -o here: a writer that replaced what it
# was given would then harm nothing outside this folder.
device() {  # NAME MAJOR MINOR SYSTEM_PATH
    mknod "$1" c "$2" "$3" 2>/dev/null || ln -s "$4" "$1"
}
# still_device NAME: still what device() made
still_device() {
    [ -c "$1" ] && [ -c /dev/null ] && [ -c /dev/full ] &&
        { [ -L "$1" ] || [ "$(stat -c %F "$1")" = "character special file" ]; }
}
for name in null.png null.exr null.glsl; do
    device "$name" 1 3 /dev/null
    if [ "$name" = null.glsl ]; then
        "$SDFC" --emit-glsl "$SCENE" -o "$name"
    else
        "$SDFC" "$SCENE" --size 8x8 -o "$name"
    fi
    st=$?
    if [ $st -eq 0 ] && still_device "$name" && no_temps .; then
        ok "-o $name ($(stat -c %F "$name") to 1,3): written into the device, not replaced"
    else
        bad "-o $name: exit $st, $(ls -l "$name")"
    fi
done

# ---- permissions -------------------------------------------------------------------

for ext in png glsl; do
    echo keep > "ro.$ext"
    chmod 0444 "ro.$ext"
    if [ $ext = png ]; then
        "$SDFC" "$SCENE" --size 8x8 -o "ro.$ext" 2> ro.err
    else
        "$SDFC" --emit-glsl "$SCENE" -o "ro.$ext" 2> ro.err
    fi
    st=$?
    if [ $st -eq 3 ] && [ "$(cat "ro.$ext")" = keep ] && [ "$(stat -c %a "ro.$ext")" = 444 ] &&
        grep -q "cannot write 'ro.$ext': .*write-protected" ro.err && no_temps .; then
        ok "-o a 0444 .$ext: refused (exit 3), the file as it was"
    else
        bad "-o a 0444 .$ext: exit $st, mode $(stat -c %a "ro.$ext"): $(cat ro.err)"
    fi
done
for ext in png exr glsl; do
    echo old > "rw.$ext"
    chmod 0640 "rw.$ext"
    if [ $ext = glsl ]; then
        "$SDFC" --emit-glsl "$SCENE" -o "rw.$ext"
    else
        "$SDFC" "$SCENE" --size 8x8 -o "rw.$ext"
    fi
    st=$?
    if [ $st -eq 0 ] && [ "$(stat -c %a "rw.$ext")" = 640 ] && [ "$(head -c 4 "rw.$ext")" != old ]; then
        ok "-o a 0640 .$ext: replaced, still 0640"
    else
        bad "-o a 0640 .$ext: exit $st, mode $(stat -c %a "rw.$ext")"
    fi
done

# ---- numbers on the command line -------------------------------------------------

for args in "--size 4294967312x4294967312" "--size 16x4294967312" "--size 99999999999999999999x8" \
    "--width 4294967312" "--height -4294967280" "--threads 4294967297" "--max-steps 4294967297" \
    "--eps 1e999" "--max-dist 1e39"; do
    # shellcheck disable=SC2086
    "$SDFC" "$SCENE" $args -o wrap.png 2> wrap.err
    st=$?
    if [ $st -eq 2 ] && [ ! -e wrap.png ] && grep -Eq "needs|must be" wrap.err; then
        ok "$args: refused (exit 2)"
    else
        bad "$args: exit $st, $(cat wrap.err)"
    fi
    rm -f wrap.png
done

# ---- EXR: finite in float stays finite in half ------------------------------------

printf 'camera { from: [0, 0, 5]; at: [0, 0, 0]; }\nrender { size: [64, 16]; background: [1e38, -1e38, 0.5]; }\nscene sphere(0.1).translate([0, 50, 0]);\n' > huge.sdf
"$SDFC" huge.sdf -o huge.exr && python3 "$ROOT/tests/exr_stats.py" huge.exr > huge.txt
want="B half min=0.5 max=0.5 nonfinite=0 count=1024
G half min=-65504 max=-65504 nonfinite=0 count=1024
R half min=65504 max=65504 nonfinite=0 count=1024"
if [ "$(cat huge.txt)" = "$want" ]; then
    ok "EXR background 1e38, -1e38: 65504 and -65504 (finite), not infinities"
else
    bad "EXR background 1e38: $(cat huge.txt)"
fi

# ---- refused before the work -------------------------------------------------------

# effects.sdf at 2000x2000 renders for many seconds; each of these must be
# refused before it starts.
ms() { echo $(( $(date +%s%N) / 1000000 )); }
limit=1000
[ "${SDFC_SANITIZE:-0}" = 1 ] && limit=3000
mkdir adir.png
expect_fast() {  # description, pattern in the message, command...
    local desc=$1 pat=$2 t0 t1 st
    shift 2
    t0=$(ms)
    "$@" 2> fast.err
    st=$?
    t1=$(ms)
    if [ $st -eq 3 ] && [ $((t1 - t0)) -lt $limit ] && grep -q "$pat" fast.err && no_temps .; then
        ok "$desc: refused in $((t1 - t0)) ms (exit 3)"
    else
        bad "$desc: exit $st after $((t1 - t0)) ms: $(cat fast.err)"
    fi
}
BIG=("$ROOT/examples/effects.sdf" --size 2000x2000 -q)
expect_fast "-o /nonexistent/x.png" "cannot write '/nonexistent/x.png': .*No such file" \
    "$SDFC" "${BIG[@]}" -o /nonexistent/x.png
expect_fast "-o A_DIRECTORY" "cannot write 'adir.png': it is a directory" \
    "$SDFC" "${BIG[@]}" -o adir.png
expect_fast "-o in a file, not a folder" "Not a directory" \
    "$SDFC" "${BIG[@]}" -o want.glsl/x.png
expect_fast "-o x.exr without the image plugin" "cannot load the image plugin" \
    env SDFC_IMAGE_PLUGIN="$TMP/no-such-plugin.so" "$SDFC" "${BIG[@]}" -o x.exr
expect_fast "--emit-glsl -o A_DIRECTORY" "it is a directory" \
    "$SDFC" --emit-glsl "$SCENE" -o adir.png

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
    device full.glsl 1 7 /dev/full
    expect_full "--emit-glsl -o FULL" "cannot write 'full.glsl': No space left on device" \
        "$SDFC" --emit-glsl "$SCENE" -o full.glsl
    device full.png 1 7 /dev/full
    expect_full "-o FULL.png" "cannot write 'full.png': No space left on device" \
        "$SDFC" "$SCENE" --size 8x8 -o full.png
    device full.exr 1 7 /dev/full
    expect_full "-o FULL.exr" "cannot write 'full.exr': No space left on device" \
        "$SDFC" "$SCENE" --size 8x8 -o full.exr
    "$SDFC" "$SCENE" --size 8x8 -o stats.png --stats 2> /dev/full
    st=$?
    if [ $st -eq 3 ]; then ok "--stats 2> /dev/full: exit 3"; else bad "--stats 2> /dev/full: exit $st"; fi
else
    echo "note: no /dev/full here; write errors not tested"
fi

# ---- signals -----------------------------------------------------------------------

# wait_for GLOB: waits (up to 60 s) until a file matching GLOB exists
wait_for() {
    local i
    for ((i = 0; i < 12000; i++)); do
        compgen -G "$1" > /dev/null && return 0
        kill -0 "${pids[-1]}" 2>/dev/null || return 1
        sleep 0.005
    done
    return 1
}
# A large EXR takes about a second to write: SIGTERM once its temporary
# exists (the render is over by then).
mkdir sig
printf 'camera { from: [0, 0, 5]; at: [0, 0, 0]; }\nrender { background: [0.2, 0.3, 0.4]; }\nscene sphere(0.1).translate([0, 50, 0]);\n' > empty.sdf
"$SDFC" empty.sdf --size 4096x4096 -q -o sig/big.exr &
pids+=($!)
if wait_for 'sig/.big.*.exr'; then
    kill -TERM "${pids[-1]}"
    wait "${pids[-1]}"
    st=$?
    if [ $st -eq 143 ] && [ -z "$(ls -A sig)" ]; then
        ok "SIGTERM while an EXR is written: status 143, no temporary left"
    else
        bad "SIGTERM while an EXR is written: status $st, left: $(ls -A sig)"
    fi
else
    wait "${pids[-1]}"
    bad "SIGTERM: the temporary never appeared (or sdfc ended first): $(ls -A sig)"
fi
# An EXR to a FIFO is staged in $TMPDIR and copied when a reader opens the
# FIFO; SIGINT while it waits (env: a background job would ignore SIGINT).
mkdir stage
mkfifo sig.exr
TMPDIR=$TMP/stage env --default-signal=INT "$SDFC" "$SCENE" --size 8x8 -o sig.exr &
pids+=($!)
if wait_for 'stage/.sdfc-sig.*.exr'; then
    kill -INT "${pids[-1]}"
    wait "${pids[-1]}"
    st=$?
    if [ $st -eq 130 ] && [ -z "$(ls -A stage)" ] && [ -p sig.exr ]; then
        ok "SIGINT while a staged EXR waits for a FIFO: status 130, no staging file left"
    else
        bad "SIGINT while staged: status $st, left: $(ls -A stage)"
    fi
else
    kill "${pids[-1]}" 2>/dev/null
    wait "${pids[-1]}"
    bad "SIGINT: the staging file never appeared: $(ls -l sig.exr)"
fi

# ---- memory ------------------------------------------------------------------------

# Peak RSS of a 2048x2048 write, against the same command at 16x16 (the
# program and, for EXR, OpenImageIO's libraries): at most the float buffer
# (48 MiB) and a quarter more.  Writing through a whole copy of it (the
# 8-bit picture for PNG; floats and halves for EXR) was over.
if [ "${SDFC_SANITIZE:-0}" = 1 ]; then
    echo "note: peak memory not checked under the sanitizers"
else
    buf_kb=$((2048 * 2048 * 3 * 4 / 1024))
    for ext in exr png; do
        small=$(/usr/bin/time -f %M "$SDFC" empty.sdf --size 16x16 -q -o "m.$ext" 2>&1 >/dev/null | tail -n 1)
        large=$(/usr/bin/time -f %M "$SDFC" empty.sdf --size 2048x2048 -q -o "m.$ext" 2>&1 >/dev/null | tail -n 1)
        extra=$((large - small))
        if [ "$extra" -le $((buf_kb * 5 / 4)) ]; then
            ok "2048x2048 .$ext: peak RSS $large KB, $extra KB over 16x16 (buffer $buf_kb KB)"
        else
            bad "2048x2048 .$ext: peak RSS $large KB, $extra KB over 16x16 (buffer $buf_kb KB; limit $((buf_kb * 5 / 4)))"
        fi
    done
fi

summary outputs
