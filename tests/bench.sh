#!/bin/bash
# bench.sh BUILD_DIR (make bench): what renders and start-up cost.
#
# 1. Every examples/*.sdf at 800x600 with --stats: the frame time (time.ms,
#    the render without start-up and image writing), the whole run's wall
#    time, rays/s and field evaluations/s (evals.total / time.ms).
# 2. Start-up of the commands that write no image, `--at 0,0,0` and
#    `--check` on examples/sphere.sdf: mean wall time (hyperfine when
#    installed) and peak memory (max RSS of the child, by getrusage), against
#    the targets <= 30 ms and <= 20 MB.  PASS/FAIL is printed; the exit
#    status never depends on timings.
# 3. What the accuracy defaults cost (docs/rendering.md, "Marching"): every
#    example and hard case (tests/hard) at 640x480 on one thread, with the
#    silhouette refinement (the default, --refine 0.01) and without
#    (--refine off, the cone's answer), as evaluations per pixel, frame
#    time and their ratios; best of three frames.
# 4. The effects (tests/bench_effects.sh).
# BENCH_SIZE=WxH changes the size of part 1.
set -u
BUILD_ARG=$(cd "${1:-build}" 2>/dev/null && pwd || echo "${1:-build}")
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "$BUILD_ARG")
if [ ! -x "$SDFC" ]; then
    echo "bench: no binary $SDFC (run make)" >&2
    exit 1
fi
size=${BENCH_SIZE:-800x600}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

now_ms() { date +%s%N | awk '{ printf "%.1f", $1 / 1e6 }'; }
stat_of() { sed -n "s/^$1: //p" "$2" | head -n 1; }

echo "== renders at $size ($(nproc) cores, default threads)"
printf '%-22s %10s %10s %12s %14s %10s\n' example frame_ms wall_ms rays/s evals/s steps.mean
shopt -s nullglob
for s in examples/*.sdf; do
    t0=$(now_ms)
    if "$SDFC" "$s" -o "$tmp/out.png" --size "$size" --stats >/dev/null 2>"$tmp/stats" </dev/null; then
        t1=$(now_ms)
        ms=$(stat_of time.ms "$tmp/stats")
        rays=$(stat_of rays "$tmp/stats")
        evals=$(stat_of evals.total "$tmp/stats")
        steps=$(stat_of steps.mean "$tmp/stats")
        awk -v n="$(basename "$s" .sdf)" -v ms="$ms" -v w="$t0 $t1" -v r="$rays" -v e="$evals" -v st="$steps" \
            'BEGIN { split(w, t, " "); sec = ms / 1000; if (sec <= 0) sec = 1e-9;
                     printf "%-22s %10.1f %10.1f %12.3g %14.3g %10s\n", n, ms, t[2] - t[1], r / sec, e / sec, st }'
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
echo "== start-up (targets: <= 30 ms, <= 20 MB)"
how=loop; command -v hyperfine >/dev/null 2>&1 && how=hyperfine
printf '%-36s %9s %6s %9s %6s\n' command "mean_ms" "" "max_MB" ""
for cmd in "--at 0,0,0 examples/sphere.sdf" "--check examples/sphere.sdf"; do
    # shellcheck disable=SC2086
    ms=$(mean_ms "$SDFC" $cmd)
    # shellcheck disable=SC2086
    mb=$(max_rss_mb "$SDFC" $cmd)
    awk -v c="sdfc $cmd" -v ms="$ms" -v mb="$mb" 'BEGIN {
        printf "%-36s %9.1f %6s %9.1f %6s\n", c, ms, (ms <= 30 ? "PASS" : "FAIL"), mb, (mb <= 20 ? "PASS" : "FAIL") }'
done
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
        best=$(awk -v a="$ms" -v b="$best" 'BEGIN { print (b == "" || a < b) ? a : b }')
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
