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
need_sdfc

tmp=$(mktemp -d)
sock="sdfc-repl-test-$$"
T() { tmux -L "$sock" -f /dev/null "$@"; }
cleanup() {
    T kill-server 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT
cp tests/repl/basic.sdf "$tmp/"

# after each failed check (tests/lib.sh), the screen as it is
after_bad() {
    echo "--- screen:"
    screen | sed 's/^/| /'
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
if wait_for '^sdfc .* REPL on basic\.sdf' && wait_last 'sdf>'; then ok "banner and prompt"; else bad "banner and prompt"; fi

T send-keys -t repl 'd(0, 0, 0)' Enter
if wait_for '^-0\.25$' && wait_last 'sdf>'; then ok "d(0, 0, 0) printed -0.25"; else bad "d(0, 0, 0) printed -0.25"; fi

# Up recalls the line just typed; Enter runs it again
T send-keys -t repl Up
check "Up recalls the last line" wait_last 'sdf> d(0, 0, 0)'
T send-keys -t repl Enter
for i in $(seq 1 300); do [ "$(count_lines '-0.25')" -ge 2 ] && break; sleep 0.1; done
check "the recalled line ran again" [ "$(count_lines '-0.25')" -eq 2 ]

# Tab completes a stdlib name (one candidate) and a command
T send-keys -t repl 'sphe' Tab
check "Tab completes sphe to sphere" wait_last 'sdf> sphere'
T send-keys -t repl '(1)([3, 0, 0])' Enter
check "the completed line evaluates" wait_for '^2$'
T send-keys -t repl ':rel' Tab
check "Tab completes :rel to :reload" wait_last 'sdf> :reload'
T send-keys -t repl Enter
check ":reload" wait_for '^reloaded basic\.sdf$'
T send-keys -t repl 'sla' Tab
check "Tab completes a name of the scene (slab)" wait_last 'sdf> slab'
T send-keys -t repl C-u

# an open bracket asks for another line
T send-keys -t repl '[1,' Enter
check "continuation prompt" wait_last '...>'
T send-keys -t repl '2]' Enter
check "the two lines give [1, 2]" wait_for '^\[1, 2\]$'

# Ctrl-C abandons an unfinished input and the session goes on
T send-keys -t repl '[7,' Enter
wait_last '...>' >/dev/null
T send-keys -t repl C-c
check "Ctrl-C abandons the input" wait_last 'sdf>'
T send-keys -t repl '6 * 7' Enter
if wait_for '^42$' && [ "$(T list-panes -t repl -F '#{pane_dead}')" = 0 ]; then ok "the session goes on after Ctrl-C"; else bad "the session goes on after Ctrl-C"; fi

# a fix-it: its bytes underlined, the caret at the first
T send-keys -t repl 'let a = 5 % 2' Enter
if wait_for '^note: column 9: replace with `mod\(5, 2\)`' &&
   screen | grep -qx '             \^~~~~'; then ok "fix-it underlined"; else bad "fix-it underlined"; fi

# an error: caret under the column, after the prompt's width
T send-keys -t repl 'sphere(1) + foo' Enter
if wait_for "^error: column 13: unknown name 'foo'" &&
   screen | grep -qx '                 \^'; then ok "error with a caret"; else bad "error with a caret"; fi

T send-keys -t repl ':quit' Enter
check ":quit ends the program" wait_dead
check "history written to \$HOME/.sdfc_history" grep -qs 'sphere(1)' "$tmp/.sdfc_history"

# a new session recalls the last session's lines
T kill-session -t repl
start
wait_last 'sdf>' >/dev/null
T send-keys -t repl Up
check "history recalled in a new session" wait_last 'sdf> :quit'
T send-keys -t repl Up
check "Up twice: the line before" wait_last 'sdf> sphere(1) + foo'
T send-keys -t repl C-u C-d
check "Ctrl-D ends the program" wait_dead

summary
