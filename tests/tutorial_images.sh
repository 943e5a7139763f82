#!/bin/bash
# tutorial_images.sh SDFC OUTDIR: renders the pictures of docs/tutorial.md
# into OUTDIR, 480x320 each: OUTDIR/NN_name.png from every scene
# examples/tutorial/NN_name.sdf, and OUTDIR/03_march_steps.png, the steps
# AOV of 03_march.sdf.  `make docs` writes them to docs/images/tutorial/;
# tests/t_tutorial.sh writes them to a temporary folder and compares them
# with the committed ones.  Run from the repository root.  04_broken.sdf
# breaks its bound on purpose, so its render prints a warning.
set -eu

if [ $# -ne 2 ]; then
    echo "usage: tests/tutorial_images.sh SDFC OUTDIR" >&2
    exit 2
fi
sdfc=$1 out=$2
mkdir -p "$out"
for scene in examples/tutorial/[0-9][0-9]_*.sdf; do
    name=$(basename "$scene" .sdf)
    "$sdfc" "$scene" -o "$out/$name.png" --size 480x320 --quiet
done
"$sdfc" examples/tutorial/03_march.sdf -o "$out/03_march_steps.png" --size 480x320 \
    --aov steps --quiet
