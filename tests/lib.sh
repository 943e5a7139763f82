# lib.sh: helpers for the shell tests, in bash (source it: `. tests/lib.sh`).
# shellcheck shell=bash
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

# temp_dir VAR: a new empty folder in $VAR, removed when the script exits
# (the script's EXIT trap: a script that needs more cleanup sets its own).
temp_dir() {
    local d
    d=$(mktemp -d) || { echo "FAIL: mktemp -d failed"; exit 1; }
    printf -v "$1" '%s' "$d"
    # shellcheck disable=SC2064 # the path is fixed now, on purpose
    trap "rm -rf '$d'" EXIT
}

# The binary under test, from $SDFC or the build folder given as $1.
sdfc_bin() {
    if [ -n "${SDFC:-}" ]; then
        echo "$SDFC"
    else
        echo "$(cd "${1:-build}" && pwd)/sdfc"
    fi
}

# render OUT SCENE ARGS...: SCENE rendered by $SDFC at the caller's $size
# to the PNG OUT, its --stats in OUT.stats (the exit status is sdfc's).
render() {
    local out=$1 scene=$2
    shift 2
    "$SDFC" "$scene" -o "$out" --size "$size" --quiet --stats "$@" 2>"$out.stats" </dev/null
}

# need_sdfc: the binary under test ($SDFC) must exist; without it the
# group fails at once (a missing build is never a skip).
need_sdfc() {
    if [ ! -x "${SDFC:-}" ]; then
        echo "FAIL: no binary ${SDFC:-(SDFC is not set)}"
        exit 1
    fi
}

# stat_of NAME FILE: the value of the first `NAME: value` line of FILE (the
# form of --stats and --cross-check); empty when there is none.
stat_of() { sed -n "s/^$1: //p" "$2" | head -n 1; }

# The checks.  Every script counts with these, so that each check is one
# "ok   WHAT" or "FAIL WHAT: why" line of the log and the summary counts
# them all.  Call them in the script's own shell, never at the end of a
# pipe (`cmd | check ...` runs in a subshell and its count is lost): feed
# input with `<file`, `<<<"$text"` or `< <(cmd)`.
#
#   ok WHAT / bad WHAT        count a check that passed / failed and say so;
#                             after each bad, the script's after_bad (when
#                             it defines one) prints more: a screen, a log
#   check WHAT CMD...         ok when CMD succeeds, else bad; returns CMD's
#                             status
#   expect_output WHAT WANT CMD...
#                             CMD exits 0 and prints exactly WANT (stdout
#                             and stderr together, trailing newlines aside)
#   expect_status WHAT STATUS REGEX CMD...
#                             CMD exits with STATUS and a line of its output
#                             (stdout and stderr) matches the extended
#                             regular expression REGEX ('' for any output)
#   counts                    "P passed, F failed"
#   summary [NAME]            the group's last line, "NAME: P passed, F
#                             failed" ("P passed, F failed" without NAME),
#                             and its status: a script ends with it
#
# expect_output and expect_status leave CMD's output in $output and its
# status in $status, for checks of their own after them.
pass=0 fail=0 output='' status=0
ok() { pass=$((pass + 1)); echo "ok   $1"; }
bad() {
    fail=$((fail + 1))
    echo "FAIL $1"
    if declare -F after_bad >/dev/null; then after_bad; fi
    return 0
}
check() {
    local what=$1 st
    shift
    "$@"
    st=$?
    if [ $st -eq 0 ]; then ok "$what"; else bad "$what"; fi
    return $st
}
# show_output: the head of $output, indented, after a failed check.
show_output() { head -c 2000 <<<"$output" | sed 's/^/     | /'; }
expect_output() {
    local what=$1 want=$2
    shift 2
    output=$("$@" 2>&1)
    status=$?
    if [ $status -eq 0 ] && [ "$output" = "$want" ]; then
        ok "$what"
    else
        bad "$what: exit $status, want exit 0 and:"
        sed 's/^/     | /' <<<"$want"
        echo "     got:"
        show_output
    fi
}
expect_status() {
    local what=$1 want=$2 re=$3
    shift 3
    output=$("$@" 2>&1)
    status=$?
    if [ $status -eq "$want" ] && { [ -z "$re" ] || grep -Eq -- "$re" <<<"$output"; }; then
        ok "$what"
    else
        bad "$what: exit $status, want $want${re:+ and a line matching /$re/}"
        show_output
    fi
}
counts() { echo "$pass passed, $fail failed"; }
summary() {
    if [ $# -gt 0 ]; then echo "$1: $(counts)"; else counts; fi
    [ "$fail" -eq 0 ]
}
