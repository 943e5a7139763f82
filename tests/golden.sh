#!/bin/bash
# golden.sh BUILD_DIR: the diagnostics of every tests/errors/*.sdf, byte for byte.
#
# For each FILE.sdf, from the repository root:
#   sdfc ARGS --check FILE.sdf  stderr must equal FILE.err, which must not be
#                               empty, and no file may appear (in the
#                               repository root or beside FILE);
#   for FILE_render.sdf also    sdfc ARGS FILE_render.sdf -o TMP/out.png:
#                               stderr equal to FILE_render.render.err when
#                               that exists, else FILE_render.err; TMP stays
#                               empty (no partial or temporary file) when the
#                               exit status is 1, and holds out.png alone
#                               when it is 0.
# ARGS: the words of FILE.args when there is one (warning options such as
# -Werror=gradient), else none.  The exit status must be 1 when the expected
# text has an error line (": error: " or "sdfc: error: "), else 0: a file
# that only warns (tests/errors/warn_*.sdf) is a scene that works.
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

temp_dir tmp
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

# want_status EXPECTED_FILE: 1 when it holds an error, 0 when only warnings.
want_status() {
    if grep -qE ': error: |^sdfc: error: ' "$1" 2>/dev/null; then echo 1; else echo 0; fi
}

for f in "${files[@]}"; do
    n=$((n + 1))
    err=${f%.sdf}.err
    args=()
    [ -f "${f%.sdf}.args" ] && read -r -a args <"${f%.sdf}.args"
    want=$(want_status "$err")
    before=$(files_here "$f")
    timeout -k 5 $limit "$SDFC" "${args[@]}" --check "$f" >"$tmp/stdout" 2>"$tmp/stderr" </dev/null
    st=$?
    after=$(files_here "$f")
    if [ "${GOLDEN_UPDATE:-0}" = 1 ]; then
        cp "$tmp/stderr" "$err"; echo "wrote $err (exit $st)"
    else
        [ $st -eq "$want" ] || bad "$f: --check: exit status $st, expected $want"
        [ -s "$err" ] || bad "$f: $err is empty: a golden file shows a diagnostic"
        compare "$err" "$tmp/stderr" "--check"
        [ "$before" = "$after" ] || bad "$f: --check created a file: $(diff <(echo "$before") <(echo "$after") | grep '^>' | head -n 3)"
    fi

    case $f in
    *_render.sdf)
        rerr=${f%.sdf}.render.err
        [ -f "$rerr" ] || rerr=$err
        rm -rf "$tmp/out"; mkdir "$tmp/out"
        want=$(want_status "$rerr")
        timeout -k 5 $limit "$SDFC" "${args[@]}" "$f" -o "$tmp/out/out.png" >"$tmp/stdout" 2>"$tmp/rstderr" </dev/null
        st=$?
        if [ "${GOLDEN_UPDATE:-0}" = 1 ]; then
            if ! cmp -s "$tmp/rstderr" "$err"; then
                cp "$tmp/rstderr" "${f%.sdf}.render.err"; echo "wrote ${f%.sdf}.render.err (exit $st)"
            fi
        else
            [ $st -eq "$want" ] || bad "$f: render: exit status $st, expected $want"
            compare "$rerr" "$tmp/rstderr" "render"
            left=$(ls -A "$tmp/out")
            if [ "$want" = 1 ]; then
                [ -z "$left" ] || bad "$f: render left files behind: $left"
            else
                [ "$left" = out.png ] || bad "$f: render wrote '${left:-nothing}', expected out.png alone"
            fi
        fi
        ;;
    esac
done

echo "golden: $n files, $fail failures"
[ "$fail" -eq 0 ]
