#!/bin/bash
# t_prune.sh BUILD: tapes pruned per cell of space (docs/performance.md,
# "Pruning") change no byte of any image:
#
#   1. every example and every hard case (tests/hard) renders to the same
#      PNG bytes with --no-prune as pruned, and pruned with every tape
#      (SDFC_PRUNE_ALL=1: short tapes too, which are not pruned by default)
#      on 1 and on 2 threads; --stats says those runs pruned (all but the
#      two far from the origin, marched in double, which never prune);
#   2. N spheres (tests/bench/spheres.sh): the same bytes pruned and not,
#      for 1, 2 and 3 threads and every normal method (dual numbers run on
#      the pruned tapes too), with a mean tape length under the full one.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need_sdfc
temp_dir TMP
size=160x120
[ "${SDFC_SANITIZE:-0}" = 1 ] && size=96x72

# 1. examples and hard cases
for s in examples/*.sdf tests/hard/*.sdf; do
    n=$(basename "$s" .sdf)
    if ! render "$TMP/n.png" "$s" --no-prune --threads 1; then
        bad "$n --no-prune: $(head -n 1 "$TMP/n.png.stats")"
        continue
    fi
    render "$TMP/d.png" "$s" --threads 1
    SDFC_PRUNE_ALL=1 render "$TMP/a1.png" "$s" --threads 1
    SDFC_PRUNE_ALL=1 render "$TMP/a2.png" "$s" --threads 2
    on=$(stat_of prune.on "$TMP/a1.png.stats")
    want=1
    case $n in offset_1e5|offset_1e6) want=0 ;; esac   # marched in double: not pruned
    if ! cmp -s "$TMP/n.png" "$TMP/d.png"; then
        bad "$n: the default render differs from --no-prune"
    elif ! cmp -s "$TMP/n.png" "$TMP/a1.png" || ! cmp -s "$TMP/n.png" "$TMP/a2.png"; then
        bad "$n: pruning every tape changes the image (1 or 2 threads)"
    elif [ "$on" != "$want" ]; then
        bad "$n: SDFC_PRUNE_ALL=1 gave prune.on: $on (want $want)"
    else
        ok "$n: the same bytes pruned (prune.on: $on) and not"
    fi
done

# 2. spheres, at a size whose cells are small enough to prune (cells stop
# at a few pixels: a smaller image has bigger cells)
sh tests/bench/spheres.sh 300 > "$TMP/s.sdf"
size=200x150
render "$TMP/sn.png" "$TMP/s.sdf" --no-prune --threads 1
for t in 1 2 3; do
    render "$TMP/s$t.png" "$TMP/s.sdf" --threads "$t"
    if cmp -s "$TMP/sn.png" "$TMP/s$t.png"; then
        ok "300 spheres, $t threads: the same bytes pruned and not"
    else
        bad "300 spheres, $t threads: the pruned image differs"
    fi
done
mean=$(stat_of prune.length.mean "$TMP/s1.png.stats")
full=$(stat_of prune.length.full "$TMP/s1.png.stats")
if [ "$(stat_of prune.on "$TMP/s1.png.stats")" = 1 ] &&
   awk -v m="$mean" -v f="$full" 'BEGIN { exit !(m > 0 && m * 2 < f) }'; then
    ok "300 spheres: a mean tape of $mean instructions of $full"
else
    bad "300 spheres: pruning did not shorten the tape ($mean of $full)"
fi
for nm in dual tetra forward; do
    render "$TMP/nn.png" "$TMP/s.sdf" --no-prune --normals "$nm"
    render "$TMP/np.png" "$TMP/s.sdf" --normals "$nm"
    if cmp -s "$TMP/nn.png" "$TMP/np.png"; then
        ok "300 spheres, --normals $nm: the same bytes pruned and not"
    else
        bad "300 spheres, --normals $nm: the pruned image differs"
    fi
done

summary prune
