#!/bin/bash
# t_mcode.sh BUILD: the in-process machine code (src/mcode.c, the default
# on an AVX2 CPU) renders the interpreter's bytes (docs/internals.md,
# "Machine code"):
#
#   1. every example, every hard case (tests/hard) and the typical scene
#      (the examples alone under SDFC_SANITIZE=1) render to the same PNG bytes in machine code and with --interpret,
#      on 1 and on 2 threads, and with SDFC_PRUNE_ALL=1 SDFC_MCODE_AFTER=0
#      (every tape pruned per cell, every cell's tape compiled); the
#      machine-code runs have SDFC_MCODE_ALL=1, so that the tapes the
#      renderer leaves to the interpreter (a libm call: mcode_pays in
#      src/mcode.h) are compiled and checked too; --stats says the
#      machine-code run compiled (mcode.tapes), the pruned one its cells
#      (mcode.cells) and the --interpret run nothing, and the form is
#      avx512 where /proc/cpuinfo lists avx512f and avx512dq (mcode.isa);
#   2. the AVX2 form, forced by SDFC_MCODE_ISA=avx2 (mcode.h), on a few
#      scenes (one with libm calls; sin and cos alone and in pairs, atan
#      and atan2: wave, twist_k4, sections): the same bytes, whole and
#      pruned, on 1 and 2 threads, and mcode.isa says avx2 (on an AVX-512
#      machine both forms are checked so, the inline sin, cos, atan and
#      atan2 included);
#   2b. on an AVX-512 machine the scenes with those ops compile by default
#      (mcode_pays: they pay in that form) and give the interpreter's
#      bytes;
#   3. 300 spheres (pruned by default) the same bytes both ways on 1 and 2
#      threads, with the cells compiled as the renderer chooses and all
#      of them;
#   4. --jit wins over the machine code (no mcode lines), and --interpret
#      is refused outside rendering.
# On a CPU without AVX2 (or not x86-64) the default is the interpreter:
# the images must still match, and the mcode lines are not asked for.
# (Whether the OS saves the zmm state /proc/cpuinfo does not say; on a
# kernel that does not, the default is avx2 and that check fails.)
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
need cmp
temp_dir TMP
export XDG_CACHE_HOME="$TMP/cache"
size=200x150
[ "${SDFC_SANITIZE:-0}" = 1 ] && size=96x72
avx2=0
if [ "$(uname -m)" = x86_64 ] && grep -qw avx2 /proc/cpuinfo 2>/dev/null; then avx2=1; fi
isa=avx2
if [ $avx2 = 1 ] && grep -qw avx512f /proc/cpuinfo && grep -qw avx512dq /proc/cpuinfo; then
    isa=avx512
fi

# 1. every scene, both ways (the examples alone under SDFC_SANITIZE=1: the
# machine code itself is not instrumented, its generator is, and the
# examples' tapes have every kind of op the hard cases have)
scenes="tests/bench/typical.sdf examples/*.sdf tests/hard/*.sdf"
[ "${SDFC_SANITIZE:-0}" = 1 ] && scenes="examples/*.sdf"
for s in $scenes; do
    n=$(basename "$(dirname "$s")")_$(basename "$s" .sdf)
    if ! render "$TMP/i.png" "$s" --interpret --threads 1; then
        bad "$n --interpret: $(head -n 1 "$TMP/i.png.stats")"
        continue
    fi
    why=""
    for t in 1 2; do
        SDFC_MCODE_ALL=1 render "$TMP/m$t.png" "$s" --threads "$t" || why="$why; the default run failed ($t threads)"
        cmp -s "$TMP/i.png" "$TMP/m$t.png" || why="$why; $t threads: the image differs"
        SDFC_MCODE_ALL=1 SDFC_PRUNE_ALL=1 SDFC_MCODE_AFTER=0 render "$TMP/p$t.png" "$s" --threads "$t" || why="$why; SDFC_PRUNE_ALL=1 failed"
        cmp -s "$TMP/i.png" "$TMP/p$t.png" || why="$why; SDFC_PRUNE_ALL=1, $t threads: the image differs"
    done
    if [ $avx2 = 1 ] && ! grep -q '^mcode.tapes: [12]$' "$TMP/m1.png.stats"; then
        why="$why; no mcode.tapes line by default"
    fi
    if [ $avx2 = 1 ] && [ "$(stat_of prune.on "$TMP/p1.png.stats")" = 1 ] &&
            ! grep -q '^mcode.cells: [1-9]' "$TMP/p1.png.stats"; then
        why="$why; pruned, no cell compiled"
    fi
    if [ $avx2 = 1 ] && [ "$(stat_of mcode.isa "$TMP/m1.png.stats")" != $isa ]; then
        why="$why; mcode.isa $(stat_of mcode.isa "$TMP/m1.png.stats"), not $isa"
    fi
    grep -q '^mcode\.' "$TMP/i.png.stats" && why="$why; --interpret printed mcode lines"
    if [ -z "$why" ]; then
        ok "$n: the machine code gives the interpreter's bytes (1, 2 threads, pruned or not)"
    else
        bad "$n:${why#;}"
    fi
done

# 2. the AVX2 form, forced
for s in tests/bench/typical.sdf examples/noise.sdf examples/primitives.sdf examples/wave.sdf \
         tests/hard/twist_k4.sdf examples/sections.sdf; do
    n=$(basename "$(dirname "$s")")_$(basename "$s" .sdf)
    render "$TMP/i.png" "$s" --interpret --threads 1 || { bad "$n --interpret failed"; continue; }
    why=""
    for t in 1 2; do
        SDFC_MCODE_ISA=avx2 SDFC_MCODE_ALL=1 render "$TMP/a$t.png" "$s" --threads "$t" ||
            why="$why; the run failed ($t threads)"
        cmp -s "$TMP/i.png" "$TMP/a$t.png" || why="$why; $t threads: the image differs"
        SDFC_MCODE_ISA=avx2 SDFC_MCODE_ALL=1 SDFC_PRUNE_ALL=1 SDFC_MCODE_AFTER=0 \
            render "$TMP/q$t.png" "$s" --threads "$t" || why="$why; SDFC_PRUNE_ALL=1 failed"
        cmp -s "$TMP/i.png" "$TMP/q$t.png" || why="$why; SDFC_PRUNE_ALL=1, $t threads: the image differs"
    done
    if [ $avx2 = 1 ] && [ "$(stat_of mcode.isa "$TMP/a1.png.stats")" != avx2 ]; then
        why="$why; mcode.isa $(stat_of mcode.isa "$TMP/a1.png.stats"), not avx2"
    fi
    if [ -z "$why" ]; then
        ok "$n: the AVX2 form (SDFC_MCODE_ISA=avx2) gives the interpreter's bytes"
    else
        bad "$n, SDFC_MCODE_ISA=avx2:${why#;}"
    fi
done

# 2b. trig scenes: compiled by default in the AVX-512 form
if [ $isa = avx512 ]; then
    for s in examples/sections.sdf examples/repeat.sdf examples/twist.sdf examples/wave.sdf \
             examples/user_field.sdf; do
        n=examples_$(basename "$s" .sdf)
        render "$TMP/i.png" "$s" --interpret --threads 1 || { bad "$n --interpret failed"; continue; }
        render "$TMP/d.png" "$s" --threads 2 || { bad "$n: the default run failed"; continue; }
        if ! cmp -s "$TMP/i.png" "$TMP/d.png"; then
            bad "$n, by default: the image differs"
        elif ! grep -q '^mcode.tapes: [12]$' "$TMP/d.png.stats"; then
            bad "$n, by default: no tape compiled ($(stat_of mcode.tapes "$TMP/d.png.stats"))"
        else
            ok "$n: compiled by default in the AVX-512 form, the interpreter's bytes"
        fi
    done
fi

# 3. many spheres: pruned, cells' tapes compiled
sh tests/bench/spheres.sh 300 > "$TMP/s.sdf"
render "$TMP/si.png" "$TMP/s.sdf" --interpret --threads 1
why=""
for t in 1 2; do
    render "$TMP/sm$t.png" "$TMP/s.sdf" --threads "$t"
    cmp -s "$TMP/si.png" "$TMP/sm$t.png" || why="$why; $t threads: the image differs"
    SDFC_MCODE_AFTER=0 render "$TMP/sa$t.png" "$TMP/s.sdf" --threads "$t"
    cmp -s "$TMP/si.png" "$TMP/sa$t.png" || why="$why; every cell compiled, $t threads: the image differs"
done
if [ $avx2 = 1 ] && ! grep -q '^mcode.cells: [1-9]' "$TMP/sa1.png.stats"; then
    why="$why; no cell compiled with SDFC_MCODE_AFTER=0"
fi
[ "$(stat_of prune.on "$TMP/sm1.png.stats")" = 1 ] || why="$why; not pruned"
if [ -z "$why" ]; then
    ok "300 spheres, pruned: the machine code gives the interpreter's bytes"
else
    bad "300 spheres:${why#;}"
fi

# 4. --jit first; --interpret only for rendering
if command -v cc >/dev/null 2>&1; then
    render "$TMP/j.png" examples/smooth.sdf --jit
    if grep -q '^jit.compile_ms' "$TMP/j.png.stats" && ! grep -q '^mcode\.' "$TMP/j.png.stats"; then
        ok "--jit renders with the C compiler's code, not the machine code"
    else
        bad "--jit: $(grep -E '^(jit|mcode)' "$TMP/j.png.stats" | tr '\n' ' ')"
    fi
fi
"$SDFC" --check examples/smooth.sdf --interpret >/dev/null 2>"$TMP/c.err"
st=$?
if [ $st = 2 ] && grep -q -- "--interpret is only for rendering" "$TMP/c.err"; then
    ok "--interpret outside rendering: a usage error (exit 2)"
else
    bad "--check --interpret: exit $st, $(head -n 1 "$TMP/c.err")"
fi

summary mcode
