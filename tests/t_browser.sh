#!/bin/bash
# t_browser.sh BUILD_DIR: the paste-box page (docs/demo) in headless
# Chromium: every example's snippet compiles in WebGL 2 and WebGL 1, the
# picture matches the CPU render of the same camera, a bad paste shows its
# compile log (tests/browser/demo.test.mjs says how).  SDFC_FAST=1 shows
# the first three examples only, and the sanitizer pass (SDFC_SANITIZE=1)
# passes at once: the page is the same for any build, and the sanitizer
# build's GLSL is checked by t_glsl_validate and t_corpus.  Runs `npm ci` in
# docs/demo first when its node_modules is missing.  Images go to
# BUILD/test-logs/browser/.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
BUILD_ABS=${SDFC_BUILD:-$(cd "${1:-build}" && pwd)}
if [ "${SDFC_SANITIZE:-0}" = 1 ]; then
    echo "t_browser: passed in the plain suite (the page is the same for any build)"
    exit 0
fi
need node npm python3
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$CHROMIUM" ]; then
    skip "needs Chromium at $CHROMIUM (run make deps)"
fi
need_sdfc
if [ ! -d docs/demo/node_modules/three ] || [ ! -d docs/demo/node_modules/playwright-core ]; then
    echo "npm ci in docs/demo"
    (cd docs/demo && npm ci --no-audit --no-fund) || { echo "FAIL: npm ci in docs/demo"; exit 1; }
fi
export CHROMIUM
exec node tests/browser/demo.test.mjs "$SDFC" "$BUILD_ABS/test-logs/browser"
