#!/bin/bash
# t_stdlib_doc.sh BUILD_DIR: docs/language.md's stdlib tables match the doc
# comments of stdlib/*.sdf, and every stdlib fn has its two doc lines.
cd "$(dirname "$0")/.." || exit 1
if python3 tests/stdlib_doc.py --check docs/language.md; then
    echo "stdlib tables of docs/language.md are up to date"
else
    exit 1
fi
