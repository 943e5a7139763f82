#!/bin/bash
# golden.sh BUILD_DIR: the diagnostics of every tests/errors/*.sdf, byte for byte.
#
# For each FILE.sdf, from the repository root:
#   sdfc --check FILE.sdf       stderr must equal FILE.err, exit status 1,
#                               and no file may appear (in the repository
#                               root or beside FILE);
#   for FILE_render.sdf also    sdfc FILE_render.sdf -o TMP/out.png: stderr
#                               equal to FILE_render.render.err when that
#                               exists, else FILE_render.err; exit status 1;
#                               TMP stays empty (no partial or temporary file).
# GOLDEN_UPDATE=1 writes the .err files from what sdfc prints instead (then
# read them: they are the specification).
set -u
BUILD_ARG=$(cd "${1:-build}" 2>/dev/null && pwd || echo "${1:-build}")
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "$BUILD_ARG")

shopt -s nullglob
files=(tests/errors/*.sdf)
if [ ${#files[@]} -eq 0 ]; then
    skip "no tests/errors/*.sdf yet"
fi
need_sdfc

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
limit=20
[ "${SDFC_SANITIZE:-0}" = 1 ] && limit=60

n=0

# compare EXPECTED ACTUAL WHAT: byte-for-byte, with a diff on mismatch.
compare() {
    if [ ! -f "$1" ]; then
        bad "$f: $3: no expected file $1"
    elif ! cmp -s "$1" "$2"; then
        bad "$f: $3: stderr differs from $1"
        diff -u "$1" "$2" | head -n 20 | sed 's/^/    /'
    else
        ok "$f: $3"
    fi
}

# The plain files in the repository root and beside FILE (where an output
# file would land; folders are left out: others may be building).
files_here() {
    find . "$(dirname "$1")" -maxdepth 1 -type f | sort
}

for f in "${files[@]}"; do
    n=$((n + 1))
    err=${f%.sdf}.err
    before=$(files_here "$f")
    timeout -k 5 $limit "$SDFC" --check "$f" >"$tmp/stdout" 2>"$tmp/stderr" </dev/null
    st=$?
    after=$(files_here "$f")
    if [ "${GOLDEN_UPDATE:-0}" = 1 ]; then
        cp "$tmp/stderr" "$err"; echo "wrote $err (exit $st)"
    else
        [ $st -eq 1 ] || bad "$f: --check: exit status $st, expected 1"
        compare "$err" "$tmp/stderr" "--check"
        [ "$before" = "$after" ] || bad "$f: --check created a file: $(diff <(echo "$before") <(echo "$after") | grep '^>' | head -n 3)"
    fi

    case $f in
    *_render.sdf)
        rerr=${f%.sdf}.render.err
        [ -f "$rerr" ] || rerr=$err
        rm -rf "$tmp/out"; mkdir "$tmp/out"
        timeout -k 5 $limit "$SDFC" "$f" -o "$tmp/out/out.png" >"$tmp/stdout" 2>"$tmp/rstderr" </dev/null
        st=$?
        if [ "${GOLDEN_UPDATE:-0}" = 1 ]; then
            if ! cmp -s "$tmp/rstderr" "$err"; then
                cp "$tmp/rstderr" "${f%.sdf}.render.err"; echo "wrote ${f%.sdf}.render.err (exit $st)"
            fi
        else
            [ $st -eq 1 ] || bad "$f: render: exit status $st, expected 1"
            compare "$rerr" "$tmp/rstderr" "render"
            left=$(ls -A "$tmp/out")
            [ -z "$left" ] || bad "$f: render left files behind: $left"
        fi
        ;;
    esac
done

echo "golden: $n files, $fail failures"
[ "$fail" -eq 0 ]
