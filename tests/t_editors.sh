#!/bin/bash
# t_editors.sh BUILD_DIR: the editor grammars of lang/editors/.
#
#   names     lang/editors/names.py --check: the keyword, builtin and stdlib
#             lists of both grammars are those of lang/lexer.re, src/sema.h
#             and stdlib/*.sdf (a new builtin without `python3
#             lang/editors/names.py` fails here)
#   vscode    the extension's JSON files parse, the manifest's paths exist,
#             its package-lock.json records no download address
#   textmate  tests/editors/textmate.test.mjs: vscode-textmate and
#             vscode-oniguruma (npm ci in lang/editors/vscode, make deps)
#             tokenize every example and stdlib file, and the places of
#             tests/editors/scopes.txt have their scopes
#   vim       tests/editors/vim_scopes.py: Debian's vim, headless, detects
#             the file type, loads the syntax without a message, and the
#             same places have their syntax groups
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
need python3 node vim

VS=lang/editors/vscode
[ -d "$VS/node_modules/vscode-textmate" ] && [ -d "$VS/node_modules/vscode-oniguruma" ] \
    || skip "no $VS/node_modules (run make deps: npm ci in $VS)"

# feed CMD's ok/FAIL lines into this shell's counts
count_lines() {
    local line
    while IFS= read -r line; do
        case $line in
        'ok   '*) ok "${line#ok   }" ;;
        'FAIL '*) bad "${line#FAIL }" ;;
        *) echo "$line" ;;
        esac
    done
}

expect_status "names: the grammars' name lists match the sources" 0 '' \
    python3 lang/editors/names.py --check

check_json() {
    python3 - "$VS" <<'PY'
import json, os, sys
vs = sys.argv[1]
pkg = json.load(open(os.path.join(vs, 'package.json')))
json.load(open(os.path.join(vs, 'language-configuration.json')))
grammar = json.load(open(os.path.join(vs, 'syntaxes/sdf.tmLanguage.json')))
assert grammar['scopeName'] == 'source.sdf', grammar['scopeName']
for lang in pkg['contributes']['languages']:
    assert os.path.isfile(os.path.join(vs, lang['configuration'])), lang['configuration']
    assert '.sdf' in lang['extensions']
for g in pkg['contributes']['grammars']:
    assert os.path.isfile(os.path.join(vs, g['path'])), g['path']
    assert g['scopeName'] == grammar['scopeName']
PY
}
check "vscode: the manifest, the language configuration and the grammar parse and agree" check_json
if grep -q '"resolved"' "$VS/package-lock.json"; then
    bad "vscode: $VS/package-lock.json records download addresses (\"resolved\")"
else
    ok "vscode: $VS/package-lock.json records no download address"
fi

# run_counted WHAT CMD...: CMD's ok/FAIL lines counted here; CMD failing
# without a FAIL line (a crash) is one more failure.
run_counted() {
    local what=$1 st before=$fail
    shift
    "$@" >"$tmp/out" 2>&1
    st=$?
    count_lines < <(grep -v '^[0-9]* passed, [0-9]* failed$' "$tmp/out")
    if [ $st -ne 0 ] && [ $fail -eq $before ]; then
        bad "$what: exit $st"
        tail -n 20 "$tmp/out" | sed 's/^/     | /'
    fi
}
temp_dir tmp
run_counted textmate node tests/editors/textmate.test.mjs
run_counted vim python3 tests/editors/vim_scopes.py vim

summary t_editors
