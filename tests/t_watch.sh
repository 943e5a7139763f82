#!/bin/bash
# t_watch.sh BUILD: sdfc SCENE -o OUT --watch (docs/cli.md, "--watch";
# src/watch.h).  One sdfc runs in the background for the whole script and
# is driven by edits:
#   first image   written, with its "[HH:MM:SS] wrote out.png in T s" line
#   in place      the scene rewritten in place: a new image (other bytes)
#   by rename     a new text written beside it and renamed over it (how vim
#                 and VS Code save): a new image, the folder still watched
#   an error      a scene with a syntax error: the located diagnostic, the
#                 "kept as it was" line, out.png byte for byte unchanged
#   fixed         the error fixed: a new image
#   an import     the imported module edited: a new image; then an import
#                 added by an edit, created afterwards, and edited: each a
#                 new image
#   SIGINT        while it waits: exit status 0, no temporary left
# and a second one is stopped by SIGTERM in the middle of a long render:
# status 143, the image as it was, no temporary.  Every wait is bounded,
# and a watchdog kills what is left, so a broken build cannot hang the suite.
set -u
. "$(dirname "$0")/lib.sh"
need md5sum
SDFC=$(sdfc_bin "${1:-build}")
TMP=$(mktemp -d)
pid='' dog=''
cleanup() {
    [ -n "$pid" ] && kill -KILL "$pid" 2>/dev/null
    [ -n "$dog" ] && kill "$dog" 2>/dev/null
    rm -rf "$TMP"
}
trap cleanup EXIT
cd "$TMP" || exit 1
# an ASan build starts and renders several times slower
WAIT=${SDFC_SANITIZE:+40}
WAIT=${WAIT:-15}
SETTLE=${SDFC_SANITIZE:+3}
SETTLE=${SETTLE:-1}

after_bad() { echo "     log:"; sed 's/^/     | /' log 2>/dev/null | tail -n 20; }

# until_true SECONDS CMD...: CMD every 50 ms until it succeeds; false when
# the time runs out
until_true() {
    local limit=$(($1 * 20)) k
    shift
    for ((k = 0; k < limit; k++)); do
        "$@" && return 0
        sleep 0.05
    done
    return 1
}
sum() { md5sum < "$1" 2>/dev/null | cut -d' ' -f1; }
lines() { grep -c -- "$1" log 2>/dev/null; }
more_lines() { [ "$(lines "$1")" -gt "$2" ]; }
no_temps() { [ -z "$(find . -maxdepth 1 -name '.*.??????*' -print -quit)" ]; }

# start SCENE OUT: sdfc --watch in the background, its stderr in log.  A
# background job of a script would ignore SIGINT: env gives it back.
start() {
    env --default-signal=INT "$SDFC" "$1" -o "$2" --watch --threads 1 2> log &
    pid=$!
    (sleep $((WAIT * 8)); kill -KILL "$pid") 2>/dev/null &
    dog=$!
}
stop_dog() { kill "$dog" 2>/dev/null; wait "$dog" 2>/dev/null; dog=''; }

# edited WHAT: after an edit, a new image with other bytes and one more
# "wrote" line
wrote=0 last=''
edited() {
    if until_true "$WAIT" more_lines 'wrote out.png in' "$wrote" &&
        until_true "$WAIT" eval '[ "$(sum out.png)" != "$last" ]'; then
        ok "$1: a new image and its line"
    else
        bad "$1: no new image (wrote lines $(lines 'wrote out.png in'), was $wrote)"
    fi
    wrote=$(lines 'wrote out.png in')
    last=$(sum out.png)
}

cat > shapes.sdf <<'EOF'
let radius = 0.8;
EOF
scene() {      # scene SHAPE: the scene file's text, with the import
    printf 'import "shapes";\ncamera { from: [0, 1, 4]; at: [0, 0, 0]; }\n'
    printf 'render { size: [40, 30]; }\nscene %s;\n' "$1"
}
scene 'sphere(radius)' > scene.sdf

start scene.sdf out.png
if until_true "$WAIT" grep -q 'wrote out.png in' log && [ -s out.png ] &&
    grep -Eq '^sdfc: \[[0-9]{2}:[0-9]{2}:[0-9]{2}\] wrote out.png in [0-9.]+ s$' log; then
    ok "first image written, with the time of the render"
else
    bad "first image"
fi
wrote=$(lines 'wrote out.png in')
last=$(sum out.png)
until_true "$WAIT" grep -q 'watching 2 files' log || bad "the scene and its import watched"

scene 'sphere(radius) | box([0.2, 0.2, 2])' > scene.sdf
edited "scene edited in place"

scene 'sphere(radius) | box([2, 0.1, 0.2])' > .scene.sdf.new
mv .scene.sdf.new scene.sdf
edited "scene saved by rename"

scene 'sphere(radius) | box([0.1, 2, 0.1])' > .scene.sdf.new
mv .scene.sdf.new scene.sdf
edited "scene saved by rename again (the folder still watched)"

failed=$(lines 'kept as it was')
printf 'import "shapes";\nscene sphere(radius;\n' > scene.sdf
if until_true "$WAIT" more_lines 'kept as it was' "$failed" &&
    grep -q "^scene.sdf:2:20: error: expected ')' to close '(' at 2:13" log &&
    [ "$(sum out.png)" = "$last" ] && no_temps; then
    ok "a scene with an error: reported at its line, out.png unchanged"
else
    bad "a scene with an error (out.png $(sum out.png), was $last)"
fi

scene 'sphere(radius * 0.5)' > scene.sdf
edited "the error fixed"

echo 'let radius = 1.2;' > shapes.sdf
edited "the imported module edited"

printf 'import "shapes";\nimport "more";\nrender { size: [40, 30]; }\nscene sphere(radius) | box(size);\n' > scene.sdf
until_true "$WAIT" grep -q "cannot find module 'more'" log || bad "an import not there yet: reported"
echo 'let size = [0.3, 1.5, 0.3];' > more.sdf
edited "an import added by an edit, then created"
echo 'let size = [1.5, 0.3, 0.3];' > more.sdf
edited "the new import edited"

sleep 0.3                            # waiting, not rendering
kill -INT "$pid"
if until_true "$WAIT" eval '! kill -0 "$pid" 2>/dev/null'; then
    wait "$pid"
    st=$?
    if [ $st -eq 0 ] && no_temps; then
        ok "SIGINT while waiting: exit status 0, no temporary left"
    else
        bad "SIGINT while waiting: status $st, left: $(ls -A)"
    fi
else
    bad "SIGINT while waiting: still running"
fi
pid=''
stop_dog

# SIGTERM during a render: the render's own signal status, the last image kept
scene 'sphere(radius)' > scene.sdf
start scene.sdf out.png
until_true "$WAIT" grep -q 'wrote out.png in' log || bad "second watcher: first image"
last=$(sum out.png)
printf 'import "shapes";\nrender { size: [4000, 3000]; aa: 4; ao: 8; }\nscene sphere(radius) | plane([0, 1, 0], 1);\n' > scene.sdf
sleep "$SETTLE"                      # past the quiet time: rendering now
kill -TERM "$pid"
if until_true "$WAIT" eval '! kill -0 "$pid" 2>/dev/null'; then
    wait "$pid"
    st=$?
    if [ $st -eq 143 ] && [ "$(sum out.png)" = "$last" ] && no_temps; then
        ok "SIGTERM during a render: status 143, out.png as it was, no temporary"
    else
        bad "SIGTERM during a render: status $st, out.png $(sum out.png) (was $last), left: $(ls -A)"
    fi
else
    bad "SIGTERM during a render: still running"
fi
pid=''
stop_dog

expect_status "--watch of stdin: a usage error" 2 "needs a scene file" \
    "$SDFC" - -o x.png --watch
expect_status "--watch of a missing scene: exit 3 at once" 3 "cannot read 'missing.sdf'" \
    timeout "$WAIT" "$SDFC" missing.sdf -o x.png --watch
expect_status "--help lists --watch" 0 "--watch" "$SDFC" --help

summary watch
