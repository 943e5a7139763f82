#!/bin/bash
# accuracy.sh BUILD (make accuracy): docs/accuracy.md from measurements.
#
# Runs `sdfc --accuracy` with the default sweep on every example and every
# hard case (tests/hard) at ACCURACY_SIZE (default 320x240, so that the
# whole run takes minutes, not an hour), one thread (ACCURACY_THREADS), the
# CSVs into BUILD/accuracy/, the plots of the examples into
# docs/images/accuracy/SCENE/KNOB.png; then tests/accuracy_doc.py writes
# docs/accuracy.md from the CSVs: the tables, the plots, where each default
# sits, and the command that made them.
set -eu
BUILD=${1:-build}
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "$BUILD")
need_sdfc
size=${ACCURACY_SIZE:-320x240}
threads=${ACCURACY_THREADS:-1}
out="$BUILD/accuracy"
rm -rf "$out" docs/images/accuracy
mkdir -p "$out" docs/images/accuracy
for s in examples/*.sdf tests/hard/*.sdf; do
    name=$(basename "$s" .sdf)
    case "$s" in tests/hard/*) name="hard_$name"; plot=() ;; *) plot=(--plot "docs/images/accuracy/$name") ;; esac
    echo "accuracy: $s" >&2
    "$SDFC" --accuracy "$s" --size "$size" --threads "$threads" --quiet --format csv "${plot[@]}" \
        >"$out/$name.csv"
done
rm -f docs/images/accuracy/*/*.dat
python3 tests/accuracy_doc.py "$out" "$size" "$threads" >docs/accuracy.md.tmp
mv docs/accuracy.md.tmp docs/accuracy.md
echo "accuracy: wrote docs/accuracy.md" >&2
