#!/bin/bash
# bench.sh BUILD_DIR (make bench): what renders and start-up cost.
#
# 1. docs/performance.md's table: per frame (time.ms, best of 3; sdfc's
#    own best of PAIRS, below) of the typical scene
#    (tests/bench/typical.sdf) and every examples/*.sdf at
#    800x600: sdfc's default (the machine code of src/mcode.c on an AVX2
#    CPU, else the interpreter), the native build (--jit), llvmpipe running
#    the --emit-glsl=full shader (--gl-render), each on 1 and 2 threads, and
#    evaluations per second; then N spheres (tests/bench/spheres.sh) from 10
#    to 1000, pruned (the default) and --no-prune, with the 1000/10 ratio
#    against its target (<= 5) (BENCH_PLOT=PREFIX keeps the data for the
#    plot), and every example's whole run.  The 1- and 2-thread frames
#    are taken in turn, so that both see the same spell of a shared host:
#    PAIRS (5) of each, and more, up to PAIRS_MAX (40), until the 1-thread
#    frames have taken PAIR_MS (600) ms, so that a quick frame is timed as
#    often as its noise needs (a 24 ms frame 25 times); their columns are
#    the best of each.  x2 is the best 1-thread time over the best
#    2-thread time, x2med the median of the pairs' ratios (how much the
#    host moved it), x2cpu the same from the threads' CPU time
#    (time.cpu_ms: 2 c1 / c2), what 2 threads give with a core each,
#    which a shared machine's wall time does not show, and pairs the
#    pairs taken; a line after the table counts the frames at x2 >= 1.9,
#    and another names those under it where native code was too.
# 2. Start-up: `--at 0,0,0` and `--check` on examples/sphere.sdf and a
#    64x64 PNG of it: mean wall time (hyperfine when installed) and peak
#    memory (max RSS of the child, by getrusage), against the targets <= 30
#    ms and <= 20 MB (<= 50 ms for the PNG); --emit-glsl of 5000 spheres,
#    in the grid and as one union along x = 0..4999 (<= 1 s each), and
#    compile and bounds of 1000 (<= 100 ms).  PASS/FAIL is printed; the
#    exit status never depends on timings.
# 3. What the accuracy defaults cost (docs/rendering.md, "Marching"): every
#    example and hard case (tests/hard) at 640x480 on one thread, with the
#    silhouette refinement (the default, --refine 0.01) and without
#    (--refine off, the cone's answer), as evaluations per pixel, frame
#    time and their ratios; best of three frames.
# 4. The effects (tests/bench_effects.sh).
# 5. Meshes (docs/meshes.md): examples/torus.sdf and the CSG part of
#    examples/booleans.sdf at --mesh-res 32, 64, 128 and 256: mesh time
#    (time.ms, best of 3), triangles, cells evaluated against the grid's,
#    the largest vertex error; one run, one table.
# BENCH_SIZE=WxH changes the size of part 1; PAIRS, PAIRS_MAX and PAIR_MS
# its pairs.
set -u
BUILD_ARG=$(cd "${1:-build}" 2>/dev/null && pwd || echo "${1:-build}")
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "$BUILD_ARG")
need_sdfc
size=${BENCH_SIZE:-800x600}
temp_dir tmp

now_ms() { date +%s%N | awk '{ printf "%.1f", $1 / 1e6 }'; }

better() { [ -z "$2" ] || awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < b) }'; }  # MS BEST: a new best

best_ms() {  # command...: the best time.ms of three runs (stderr --stats)
    local best="" i ms
    for i in 1 2 3; do
        "$@" --stats >/dev/null 2>"$tmp/b" </dev/null || return 1
        ms=$(stat_of time.ms "$tmp/b")
        [ -n "$ms" ] || return 1         # no time.ms (an older sdfc): not measured
        better "$ms" "$best" && best=$ms
    done
    echo "$best"
}
# pair_ms command...: the command on 1 and on 2 threads in turn, PAIRS
# runs of each or more (above): "best1 best2 x2med cpu1 cpu2 pairs", the
# best time.ms of each, the median of the pairs' ratios (1-thread /
# 2-thread time), the time.cpu_ms of each best run and the pairs taken;
# the best 1-thread run's evals.total into $tmp/pevals
PAIRS=${PAIRS:-5}
PAIRS_MAX=${PAIRS_MAX:-40}
PAIR_MS=${PAIR_MS:-600}
pair_ms() {
    local i=0 t ms b1="" b2="" c1="" c2="" r1="" ratios="" spent=0
    while [ "$i" -lt "$PAIRS" ] ||
        { [ "$i" -lt "$PAIRS_MAX" ] && awk -v s="$spent" -v b="$PAIR_MS" 'BEGIN { exit !(s < b) }'; }; do
        i=$((i + 1))
        for t in 1 2; do
            "$@" --threads "$t" --stats >/dev/null 2>"$tmp/b" </dev/null || return 1
            ms=$(stat_of time.ms "$tmp/b")
            [ -n "$ms" ] || return 1
            if [ "$t" = 1 ]; then
                r1=$ms
                spent=$(awk -v s="$spent" -v m="$ms" 'BEGIN { print s + m }')
                if better "$ms" "$b1"; then
                    b1=$ms; c1=$(stat_of time.cpu_ms "$tmp/b")
                    stat_of evals.total "$tmp/b" >"$tmp/pevals"
                fi
            else
                ratios="$ratios $(awk -v a="$r1" -v b="$ms" 'BEGIN { print (b > 0 ? a / b : 0) }')"
                if better "$ms" "$b2"; then
                    b2=$ms; c2=$(stat_of time.cpu_ms "$tmp/b")
                fi
            fi
        done
    done
    local med
    med=$(echo "$ratios" | tr ' ' '\n' | sed '/^$/d' | sort -g | awk '{ v[NR] = $1 }
        END { print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }')
    echo "$b1 $b2 $med ${c1:-nan} ${c2:-nan} $i"
}
export XDG_CACHE_HOME="$tmp/cache"    # --jit compiles once per scene, into a cache of its own

echo "== per frame at $size: sdfc against native code and llvmpipe (docs/performance.md)"
echo "   sdfc: the default (machine code compiled in-process, AVX2 or AVX-512, else the tape interpreter);"
echo "   native: --jit (the field compiled by cc, the same marcher);"
echo "   llvmpipe: --gl-render of the same scene's --emit-glsl=full shader; ratios are time / time"
echo "   columns 2: on two threads (ratio2n: sdfc / native, ratio2: sdfc / llvmpipe)"
printf '%-14s %8s %8s %6s %8s %6s %8s %8s %6s %8s %6s %6s %6s %6s %5s %9s\n' scene sdfc_ms native_ms ratio llvm_ms ratio \
    sdfc2_ms native2 ratio2n llvm2_ms ratio2 x2 x2med x2cpu pairs evals/s
shopt -s nullglob
: >"$tmp/x2.dat"
for s in tests/bench/typical.sdf examples/*.sdf; do
    n=$(basename "$s" .sdf)
    p=$(pair_ms "$SDFC" "$s" -o "$tmp/o.png" --size "$size") || { echo "$n: failed"; continue; }
    read -r a a2 x2med c1 c2 npairs <<<"$p"
    evals=$(cat "$tmp/pevals")
    j=$(best_ms "$SDFC" "$s" -o "$tmp/j.png" --size "$size" --threads 1 --jit) || j=nan
    j2=$(best_ms "$SDFC" "$s" -o "$tmp/j.png" --size "$size" --threads 2 --jit) || j2=nan
    g=$(LP_NUM_THREADS=1 best_ms "$SDFC" --gl-render "$s" -o "$tmp/g.png" --size "$size") || g=nan
    g2=$(LP_NUM_THREADS=2 best_ms "$SDFC" --gl-render "$s" -o "$tmp/g.png" --size "$size") || g2=nan
    awk -v n="$n" -v a="$a" -v j="$j" -v g="$g" -v a2="$a2" -v j2="$j2" -v g2="$g2" -v e="$evals" \
        -v m="$x2med" -v c1="$c1" -v c2="$c2" -v np="$npairs" 'BEGIN {
        printf "%-14s %8.1f %8.1f %6.2f %8.1f %6.2f %8.1f %8.1f %6.2f %8.1f %6.2f %6.2f %6.2f %6.2f %5d %9.3g\n", n, a, j, a / j,
               g, a / g, a2, j2, a2 / j2, g2, a2 / g2, a / a2, m, (c2 > 0 ? 2 * c1 / c2 : 0), np, e / (a / 1000) }'
    echo "$n $a $a2 $x2med $j $j2" >>"$tmp/x2.dat"
done
# The native build runs the same renderer, llvmpipe none of it: at 800x600,
# frames sdfc missed where native code missed too, and llvmpipe lost time
# as well, were minutes when the host gave the run less than two cores
# (docs/performance.md, "Per frame"); the line names them.
awk '{ k++; x = $2 / $3; if (x >= 1.9) ok++; if ($4 >= 1.9) okm++
       if (k == 1 || x < lo) { lo = x; lon = $1 }
       if (x < 1.9 && $6 > 0 && $5 / $6 < 1.9) { host++; hl = hl " " $1 } }
     END { if (k) printf "2 threads / 1 thread >= 1.9 (x2): %d of %d frames %s (lowest: %s %.2f); by the median pair (x2med): %d of %d\n",
                         ok, k, (ok == k ? "PASS" : "FAIL"), lon, lo, okm, k
           if (host) printf "   of those under 1.9, %d where native code (the same renderer) was under 1.9 on two threads too:%s\n", host, hl }' "$tmp/x2.dat"

echo
echo "== scaling with the scene: N spheres (tests/bench/spheres.sh) at $size, 1 thread, ms per frame"
echo "   sdfc: the default (tapes pruned per cell, docs/performance.md \"Pruning\"); unpruned: --no-prune;"
echo "   ratio: sdfc / native; len: the mean tape length evaluated (prune.length.mean) of the full one"
printf '%-8s %9s %11s %9s %9s %9s %12s %14s\n' spheres sdfc_ms unpruned_ms native_ms llvm_ms ratio compile_ms len
for k in 10 30 100 300 1000; do
    sh tests/bench/spheres.sh "$k" > "$tmp/s.sdf"
    a=$(best_ms "$SDFC" "$tmp/s.sdf" -o "$tmp/o.png" --size "$size" --threads 1) || { echo "$k: failed"; continue; }
    len="$(stat_of prune.length.mean "$tmp/b")/$(stat_of prune.length.full "$tmp/b")"
    np=$(best_ms "$SDFC" "$tmp/s.sdf" -o "$tmp/n.png" --size "$size" --threads 1 --no-prune) || np=nan
    j=$(best_ms "$SDFC" "$tmp/s.sdf" -o "$tmp/j.png" --size "$size" --threads 1 --jit) || j=nan
    g=$(LP_NUM_THREADS=1 best_ms "$SDFC" --gl-render "$tmp/s.sdf" -o "$tmp/g.png" --size "$size") || g=nan
    # compile and bounds: the whole process of a 1x1 render
    t0=$(now_ms); "$SDFC" "$tmp/s.sdf" -o "$tmp/c.png" --size 1x1 --threads 1 </dev/null; t1=$(now_ms)
    awk -v n="$k" -v a="$a" -v np="$np" -v j="$j" -v g="$g" -v c="$t0 $t1" -v len="$len" 'BEGIN { split(c, t, " ");
        printf "%-8s %9.1f %11.1f %9.1f %9.1f %9.2f %12.1f %14s\n", n, a, np, j, g, a / j, t[2] - t[1], len }'
    echo "$k $a $j $g $np" >> "$tmp/scaling.dat"
done
awk '{ if ($1 == 10) { s10 = $2; n10 = $5 } if ($1 == 1000) { s1000 = $2; n1000 = $5 } }
     END { if (s10 > 0) printf "1000 spheres / 10 spheres, sdfc (pruned): %.1fx (target <= 5) %s; unpruned: %.1fx\n",
                               s1000 / s10, (s1000 / s10 <= 5 ? "PASS" : "FAIL"), n1000 / n10 }' "$tmp/scaling.dat"
if [ -n "${BENCH_PLOT:-}" ]; then
    cp "$tmp/scaling.dat" "$BENCH_PLOT.dat"
    echo "(scaling data in $BENCH_PLOT.dat)"
fi

echo
echo "== whole runs at $size (default threads): wall time, rays/s"
printf '%-22s %10s %10s %12s %10s\n' example frame_ms wall_ms rays/s steps.mean
for s in examples/*.sdf; do
    t0=$(now_ms)
    if "$SDFC" "$s" -o "$tmp/out.png" --size "$size" --stats >/dev/null 2>"$tmp/stats" </dev/null; then
        t1=$(now_ms)
        ms=$(stat_of time.ms "$tmp/stats")
        rays=$(stat_of rays "$tmp/stats")
        steps=$(stat_of steps.mean "$tmp/stats")
        awk -v n="$(basename "$s" .sdf)" -v ms="$ms" -v w="$t0 $t1" -v r="$rays" -v st="$steps" \
            'BEGIN { split(w, t, " "); sec = ms / 1000; if (sec <= 0) sec = 1e-9;
                     printf "%-22s %10.1f %10.1f %12.3g %10s\n", n, ms, t[2] - t[1], r / sec, st }'
    else
        printf '%-22s failed: %s\n' "$(basename "$s" .sdf)" "$(head -n 1 "$tmp/stats")"
    fi
done

# peak RSS in MB of one run of the command, by getrusage of the child
max_rss_mb() {
    python3 - "$@" <<'PY'
import os, subprocess, sys
p = subprocess.Popen(sys.argv[1:], stdin=subprocess.DEVNULL,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
_, status, ru = os.wait4(p.pid, 0)
print("%.1f" % (ru.ru_maxrss / 1024.0))
PY
}

# mean wall time in ms of the command
mean_ms() {
    if command -v hyperfine >/dev/null 2>&1; then
        hyperfine -N --warmup 3 --runs 30 --export-json "$tmp/h.json" "$*" >/dev/null 2>&1 &&
            python3 -c 'import json,sys; print("%.1f" % (json.load(open(sys.argv[1]))["results"][0]["mean"] * 1000))' "$tmp/h.json" &&
            return
    fi
    local i t0 t1
    t0=$(date +%s%N)
    for i in $(seq 20); do "$@" >/dev/null 2>&1 </dev/null; done
    t1=$(date +%s%N)
    awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f\n", (b - a) / 20 / 1e6 }'
}

echo
echo "== start-up (targets: --at, --check <= 30 ms and <= 20 MB; a 64x64 PNG <= 50 ms)"
how=loop; command -v hyperfine >/dev/null 2>&1 && how=hyperfine
printf '%-36s %9s %6s %9s %6s\n' command "mean_ms" "" "max_MB" ""
for cmd in "--at 0,0,0 examples/sphere.sdf" "--check examples/sphere.sdf" \
           "examples/sphere.sdf -o $tmp/small.png --size 64x64"; do
    # shellcheck disable=SC2086
    ms=$(mean_ms "$SDFC" $cmd)
    # shellcheck disable=SC2086
    mb=$(max_rss_mb "$SDFC" $cmd)
    awk -v c="sdfc $cmd" -v ms="$ms" -v mb="$mb" 'BEGIN {
        big = c ~ /64x64/; lim = big ? 50 : 30
        printf "%-36s %9.1f %6s %9.1f %6s\n", substr(c, 1, 36), ms, (ms <= lim ? "PASS" : "FAIL"), mb,
               (big ? "" : mb <= 20 ? "PASS" : "FAIL") }'
done
sh tests/bench/spheres.sh 5000 > "$tmp/s5000.sdf"
ms=$(mean_ms "$SDFC" --emit-glsl "$tmp/s5000.sdf")
awk -v ms="$ms" 'BEGIN { printf "%-36s %9.1f %6s\n", "sdfc --emit-glsl (5000 spheres)", ms, (ms <= 1000 ? "PASS" : "FAIL") }'
# one union(...) of 5000 spheres along x = 0..4999: most parts are found
# only in the wider search boxes (src/scene.c, field_bounds_ex)
awk 'BEGIN { printf "scene union("
             for (i = 0; i < 5000; i++) printf "%ssphere(0.4).translate([%d, 0, 0])", (i ? ", " : ""), i
             print ");" }' > "$tmp/spread.sdf"
ms=$(mean_ms "$SDFC" --emit-glsl "$tmp/spread.sdf")
awk -v ms="$ms" 'BEGIN { printf "%-36s %9.1f %6s\n", "sdfc --emit-glsl (union, x = 0..4999)", ms, (ms <= 1000 ? "PASS" : "FAIL") }'
sh tests/bench/spheres.sh 1000 > "$tmp/s1000.sdf"
ms=$(mean_ms "$SDFC" "$tmp/s1000.sdf" -o "$tmp/c.png" --size 1x1 --threads 1)
awk -v ms="$ms" 'BEGIN { printf "%-36s %9.1f %6s\n", "compile+bounds, 1000 spheres (1x1)", ms, (ms <= 100 ? "PASS" : "FAIL") }' 
echo "(times by $how; the build's CFLAGS apply: bench the default -O2 build)"

echo
echo "== accuracy defaults: silhouette refinement on (default) vs --refine off, 640x480, 1 thread"
printf '%-22s %9s %9s %7s %9s %9s %7s %7s %7s\n' scene evals/px off/px ratio ms off_ms ratio stuck off_stuck
best_of3() {  # scene, extra args...: "evals_per_px time_ms stuck" (time: best of 3)
    local s=$1 best="" e="" st="" i
    shift
    for i in 1 2 3; do
        "$SDFC" "$s" -o "$tmp/acc.png" --size 640x480 --threads 1 --stats "$@" >/dev/null 2>"$tmp/acc" </dev/null || return 1
        local ms
        ms=$(stat_of time.ms "$tmp/acc")
        e=$(stat_of evals.total "$tmp/acc")
        st=$(stat_of rays.stuck "$tmp/acc")
        better "$ms" "$best" && best=$ms
    done
    awk -v e="$e" -v ms="$best" -v st="$st" 'BEGIN { printf "%.2f %.1f %d\n", e / (640 * 480), ms, st }'
}
for s in examples/*.sdf tests/hard/*.sdf; do
    on=$(best_of3 "$s") && off=$(best_of3 "$s" --refine off) || { echo "$s: failed"; continue; }
    awk -v n="$(basename "$s" .sdf)" -v a="$on" -v b="$off" 'BEGIN { split(a, x, " "); split(b, y, " ");
        printf "%-22s %9.2f %9.2f %7.3f %9.1f %9.1f %7.3f %7d %7d\n", n, x[1], y[1], x[1] / y[1],
               x[2], y[2], x[2] / y[2], x[3], y[3] }'
done

echo
echo "== effects (what each declared effect costs; docs/effects.md)"
bash tests/bench_effects.sh "$BUILD_ARG" 640 480

echo
echo "== meshes (docs/meshes.md): dual contouring against --mesh-res, best of 3"
sed 's/^scene .*/scene part;/; /^    | part/d' examples/booleans.sdf >"$tmp/part.sdf"
printf '%-8s %6s %10s %10s %12s %12s %12s\n' scene res time_ms triangles cells_eval cells_total vertex_err
for s in examples/torus.sdf "$tmp/part.sdf"; do
    for r in 32 64 128 256; do
        ms=$(best_ms "$SDFC" "$s" -o "$tmp/m.stl" --mesh-res "$r") || { echo "$s $r: failed"; continue; }
        printf '%-8s %6s %10s %10s %12s %12s %12s\n' "$(basename "$s" .sdf)" "$r" "$ms" \
            "$(stat_of triangles "$tmp/b")" "$(stat_of cells.evaluated "$tmp/b")" \
            "$(stat_of cells.total "$tmp/b")" "$(stat_of vertex_error.max "$tmp/b")"
    done
done
