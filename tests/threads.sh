#!/bin/bash
# threads.sh BUILD_DIR: the result does not depend on the thread count.
#
# Renders examples with --threads 1, 2 and 3 (an odd split of the tiles)
# and requires byte-identical PNGs and identical --stats lines except
# the times (time.ms, time.cpu_ms, mcode.compile_ms) and the pruning's own figures
# (prune.tapes, prune.length.mean, prune.batch.mean, mcode.cells,
# mcode.cells_ms: each thread prunes, and compiles its cells, for
# itself).  Also checks that --stats prints every counter of docs/cli.md
# and
# that rays = width * height for a scene without aa.
# THREADS_EXAMPLES="a.sdf b.sdf" picks the scenes (default: every example;
# SDFC_SANITIZE=1: every third; SDFC_FAST=1: the first).
set -u
BUILD_ARG=$(cd "${1:-build}" 2>/dev/null && pwd || echo "${1:-build}")
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "$BUILD_ARG")
need cmp
need_sdfc

shopt -s nullglob
if [ -n "${THREADS_EXAMPLES:-}" ]; then
    read -r -a scenes <<<"$THREADS_EXAMPLES"
else
    scenes=(examples/*.sdf)
    if [ "${SDFC_FAST:-0}" = 1 ]; then
        scenes=("${scenes[@]:0:1}")
    elif [ "${SDFC_SANITIZE:-0}" = 1 ]; then
        # every third example: the sanitizer build is slow
        sub=()
        for ((k = 0; k < ${#scenes[@]}; k += 3)); do sub+=("${scenes[k]}"); done
        scenes=("${sub[@]}")
    fi
fi
[ ${#scenes[@]} -gt 0 ] || skip "no examples/*.sdf yet"

W=160 H=120
temp_dir tmp
names="rays steps.mean steps.p99 rays.stuck evals.primary evals.normal evals.shadow evals.ao evals.reflect evals.total time.ms time.cpu_ms"

for s in "${scenes[@]}"; do
    rendered=1 fail0=$fail
    for n in 1 2 3; do
        if ! "$SDFC" "$s" -o "$tmp/t$n.png" --size ${W}x$H --threads $n --stats \
                >/dev/null 2>"$tmp/s$n.txt" </dev/null; then
            bad "$s: --threads $n failed: $(head -n 3 "$tmp/s$n.txt")"
            rendered=0
            break
        fi
        grep -Ev '^(time\.|mcode\.(compile_ms|cells|cells_ms):|prune\.(tapes|length\.mean|batch\.mean):)' "$tmp/s$n.txt" >"$tmp/c$n.txt"
    done
    [ $rendered = 1 ] || continue
    for name in $names; do
        grep -q "^$name: " "$tmp/s1.txt" || bad "$s: --stats has no '$name:' line"
    done
    rays=$(sed -n 's/^rays: //p' "$tmp/s1.txt")
    if ! grep -Eq '(^|[{;[:space:]])aa[[:space:]]*:' "$s" && [ "$rays" != $((W * H)) ]; then
        bad "$s: rays: $rays, expected $((W * H)) (no aa)"
    fi
    for n in 2 3; do
        cmp -s "$tmp/t1.png" "$tmp/t$n.png" || bad "$s: --threads 1 and $n give different images"
        if ! cmp -s "$tmp/c1.txt" "$tmp/c$n.txt"; then
            bad "$s: --threads 1 and $n give different counts"
            diff "$tmp/c1.txt" "$tmp/c$n.txt" | head -n 10 | sed 's/^/    /'
        fi
    done
    if [ "$fail" -eq "$fail0" ]; then
        ok "$s: $(stat_of evals.total "$tmp/s1.txt") evaluations, same for 1, 2, 3 threads"
    fi
done

echo "threads: ${#scenes[@]} scenes, $fail failures"
[ "$fail" -eq 0 ]
