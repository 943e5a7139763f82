#!/bin/bash
# t_repl_tmux.sh BUILD_DIR: the REPL on a terminal, driven through tmux.
#
# Starts `sdfc --repl basic.sdf` in a detached tmux session on a private
# socket, types with send-keys and reads the screen with capture-pane:
# the banner and prompt, a result, Up recalls the last line, Tab completes
# a name and a command, an unfinished line gets the `...> ` prompt, Ctrl-C
# abandons it, an error gets a caret under its column, :quit leaves, and
# the history is in $HOME/.sdfc_history (HOME is a temporary folder) for
# the next session.
# Waiting polls the screen (up to 30 s per step); times are never asserted.
# Prints `N passed, M failed`; exit status 1 when something failed.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need tmux
if [ ! -x "$SDFC" ]; then
    echo "FAIL: no binary $SDFC"
    exit 1
fi

tmp=$(mktemp -d)
sock="sdfc-repl-test-$$"
T() { tmux -L "$sock" -f /dev/null "$@"; }
cleanup() {
    T kill-server 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
cp tests/repl/basic.sdf "$tmp/"

passed=0 failed=0
ok() { passed=$((passed + 1)); }
bad() {
    echo "FAIL: $*"
    echo "--- screen:"
    screen | sed 's/^/| /'
    failed=$((failed + 1))
}
screen() { T capture-pane -p -t repl 2>/dev/null | sed -e :a -e '/^\n*$/{$d;N;ba' -e '}'; }
last_line() { screen | grep -v '^$' | tail -n 1; }

# wait_for EXTENDED_REGEX: until a line of the screen matches.
wait_for() {
    local i
    for i in $(seq 1 300); do
        if screen | grep -qE -- "$1"; then return 0; fi
        sleep 0.1
    done
    return 1
}
# wait_last STRING: until the last non-empty line is exactly STRING.
wait_last() {
    local i
    for i in $(seq 1 300); do
        if [ "$(last_line)" = "$1" ]; then return 0; fi
        sleep 0.1
    done
    return 1
}
# wait_dead: until the program in the pane has ended.
wait_dead() {
    local i
    for i in $(seq 1 300); do
        if [ "$(T list-panes -t repl -F '#{pane_dead}' 2>/dev/null)" = 1 ]; then return 0; fi
        sleep 0.1
    done
    return 1
}
# count_lines STRING: how many lines of the screen are exactly STRING.
count_lines() { screen | grep -cxF -- "$1"; }

start() {
    T new-session -d -s repl -x 100 -y 40 -c "$tmp" \
        "env HOME='$tmp' TERM=xterm '$SDFC' --repl basic.sdf"
    T set-option -t repl remain-on-exit on >/dev/null
}

start
if wait_for '^sdfc .* REPL on basic\.sdf' && wait_last 'sdf>'; then ok; else bad "banner and prompt"; fi

T send-keys -t repl 'd(0, 0, 0)' Enter
if wait_for '^-0\.25$' && wait_last 'sdf>'; then ok; else bad "d(0, 0, 0) printed -0.25"; fi

# Up recalls the line just typed; Enter runs it again
T send-keys -t repl Up
if wait_last 'sdf> d(0, 0, 0)'; then ok; else bad "Up recalls the last line"; fi
T send-keys -t repl Enter
for i in $(seq 1 300); do [ "$(count_lines '-0.25')" -ge 2 ] && break; sleep 0.1; done
if [ "$(count_lines '-0.25')" -eq 2 ]; then ok; else bad "the recalled line ran again"; fi

# Tab completes a stdlib name (one candidate) and a command
T send-keys -t repl 'sphe' Tab
if wait_last 'sdf> sphere'; then ok; else bad "Tab completes sphe to sphere"; fi
T send-keys -t repl '(1)([3, 0, 0])' Enter
if wait_for '^2$'; then ok; else bad "the completed line evaluates"; fi
T send-keys -t repl ':rel' Tab
if wait_last 'sdf> :reload'; then ok; else bad "Tab completes :rel to :reload"; fi
T send-keys -t repl Enter
if wait_for '^reloaded basic\.sdf$'; then ok; else bad ":reload"; fi
T send-keys -t repl 'sla' Tab
if wait_last 'sdf> slab'; then ok; else bad "Tab completes a name of the scene (slab)"; fi
T send-keys -t repl C-u

# an open bracket asks for another line
T send-keys -t repl '[1,' Enter
if wait_last '...>'; then ok; else bad "continuation prompt"; fi
T send-keys -t repl '2]' Enter
if wait_for '^\[1, 2\]$'; then ok; else bad "the two lines give [1, 2]"; fi

# Ctrl-C abandons an unfinished input and the session goes on
T send-keys -t repl '[7,' Enter
wait_last '...>' >/dev/null
T send-keys -t repl C-c
if wait_last 'sdf>'; then ok; else bad "Ctrl-C abandons the input"; fi
T send-keys -t repl '6 * 7' Enter
if wait_for '^42$' && [ "$(T list-panes -t repl -F '#{pane_dead}')" = 0 ]; then ok; else bad "the session goes on after Ctrl-C"; fi

# an error: caret under the column, after the prompt's width
T send-keys -t repl 'sphere(1) + foo' Enter
if wait_for "^error: column 13: unknown name 'foo'" &&
   screen | grep -qx '                 \^'; then ok; else bad "error with a caret"; fi

T send-keys -t repl ':quit' Enter
if wait_dead; then ok; else bad ":quit ends the program"; fi
if grep -q 'sphere(1)' "$tmp/.sdfc_history" 2>/dev/null; then ok; else bad "history written to \$HOME/.sdfc_history"; fi

# a new session recalls the last session's lines
T kill-session -t repl
start
wait_last 'sdf>' >/dev/null
T send-keys -t repl Up
if wait_last 'sdf> :quit'; then ok; else bad "history recalled in a new session"; fi
T send-keys -t repl Up
if wait_last 'sdf> sphere(1) + foo'; then ok; else bad "Up twice: the line before"; fi
T send-keys -t repl C-u C-d
if wait_dead; then ok; else bad "Ctrl-D ends the program"; fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
