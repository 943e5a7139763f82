#!/bin/bash
# t_stdlib_doc.sh BUILD_DIR: docs/language.md's stdlib tables match the doc
# comments of stdlib/*.sdf, and every stdlib fn has its two doc lines.
# Its last line says so, or the check fails.
set -u
cd "$(dirname "$0")/.." || exit 1
. tests/lib.sh
if check "docs/language.md against stdlib/*.sdf (tests/stdlib_doc.py)" \
        python3 tests/stdlib_doc.py --check docs/language.md; then
    echo "stdlib tables of docs/language.md are up to date"
fi
[ "$fail" -eq 0 ]
