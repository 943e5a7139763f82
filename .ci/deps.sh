#!/bin/bash
# deps.sh: installs the Debian packages sdfc needs (README.md) and the npm
# modules of the demo page and of the VS Code grammar's test.  Idempotent: asks dpkg first, and runs
# `apt-get update` and `apt-get install` only for what is missing.
# Called by `make deps`; needs root (or sudo) only when something is missing.
set -eu

cd "$(dirname "$0")/.."

packages=(
    re2c bison pkg-config make gcc g++     # build
    clang libclang-rt-14-dev               # the clang build; make fuzz (libFuzzer, sanitizers)
    libopenimageio-dev                     # images (the dlopen()ed plugin)
    libcmocka-dev                          # unit tests
    libedit-dev                            # REPL line editing
    libpng-dev                             # PNG, without the plugin
    glslang-tools                          # GLSL validation
    libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri   # llvmpipe cross-check
    chromium                               # browser test of docs/demo
    tmux                                   # REPL terminal test
    vim                                    # the Vim syntax file's test (tests/t_editors.sh)
    python3                                # test runners
    imagemagick                            # image comparison in tests
    admesh                                 # reads back the STL meshes (tests/t_mesh.sh)
    hyperfine                              # make bench
    gnuplot-nox                            # sdfc --accuracy --plot, make accuracy
    parallel bc                            # tests/t_tiles.sh: docs/distributed.md's commands
)

installed() {
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'
}

missing=()
for p in "${packages[@]}"; do
    installed "$p" || missing+=("$p")
done
# node and npm: a node that already brings its own npm must not meet
# Debian's npm package (they conflict); install Debian's only when absent.
if ! command -v node >/dev/null 2>&1; then
    missing+=(nodejs)
fi
if ! command -v npm >/dev/null 2>&1; then
    missing+=(npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
    echo "deps: all Debian packages present"
else
    sudo=
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null 2>&1; then
            sudo=sudo
        else
            echo "deps: missing ${missing[*]}; run as root to install them" >&2
            exit 1
        fi
    fi
    echo "deps: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -q
    $sudo apt-get install -y -q "${missing[@]}"
fi

# The npm modules, each from its lock file: the demo page's (three.js,
# playwright-core for its browser test) and the VS Code grammar's test
# (vscode-textmate, vscode-oniguruma; tests/t_editors.sh).
for dir in docs/demo lang/editors/vscode; do
    if [ -f "$dir/package-lock.json" ]; then
        if [ -d "$dir/node_modules" ]; then
            echo "deps: $dir/node_modules present"
        else
            echo "deps: npm ci in $dir"
            (cd "$dir" && npm ci --no-audit --no-fund)
        fi
    fi
done
