# lib.sh: helpers for the shell tests (source it: `. tests/lib.sh`).
#
# tests/run.sh runs every test group from the repository root with:
#   SDFC         absolute path of the sdfc binary under test
#   SDFC_BUILD   absolute path of its build folder
#   SDFC_SANITIZE=1 in the ASan/UBSan build, SDFC_FAST=1 for a quick run
#   CI=true      in CI
# A group exits 0 (pass), 77 (skipped; its last line says why) or anything
# else (fail).  Its last line of output is shown as its summary.

# need TOOL...: a missing tool skips the test, except in CI where it fails.
need() {
    local t
    for t in "$@"; do
        if ! command -v "$t" >/dev/null 2>&1; then
            if [ "${CI:-}" = true ]; then
                echo "FAIL: needs '$t', which is missing (run make deps)"
                exit 1
            fi
            echo "skip: needs '$t', which is missing (run make deps)"
            exit 77
        fi
    done
}

# skip REASON: skips outside CI, fails in CI.
skip() {
    if [ "${CI:-}" = true ]; then
        echo "FAIL: cannot run in CI: $*"
        exit 1
    fi
    echo "skip: $*"
    exit 77
}

# The binary under test, from $SDFC or the build folder given as $1.
sdfc_bin() {
    if [ -n "${SDFC:-}" ]; then
        echo "$SDFC"
    else
        echo "$(cd "${1:-build}" && pwd)/sdfc"
    fi
}

# ok MESSAGE / bad MESSAGE: count a check that passed / failed and say so;
# summary NAME: the group's last line, "NAME: P passed, F failed", and its
# status (a script ends with it).  Scripts with counters of their own
# define their own ok and bad after sourcing this file.
pass=0 fail=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() { fail=$((fail + 1)); echo "FAIL $1"; }
summary() {
    echo "$1: $pass passed, $fail failed"
    [ "$fail" -eq 0 ]
}
