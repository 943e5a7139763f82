#!/bin/bash
# t_tutorial.sh BUILD_DIR: docs/tutorial.md and its scenes stay true.
#
#   scenes     every examples/tutorial/*.sdf renders at 96x64 (exit 0, a PNG
#              written) and passes `sdfc --check` (exit 0); the check is
#              silent for every scene but NN_broken.sdf, which must warn
#              (it breaks its Lipschitz bound on purpose)
#   commands   every `$ ` command of the tutorial's console blocks runs and
#              prints what the tutorial shows (tests/doc_commands.py)
#   excerpts   every line of an `sdf` block of the tutorial is a line of one
#              of its scenes (the excerpts show the files as they are)
#   links      every examples/tutorial/*.sdf and images/tutorial/*.png the
#              tutorial names exists; every scene is named in it and has
#              its picture
#   pictures   docs/images/tutorial/ holds exactly what `make docs` renders
#              (tests/tutorial_images.sh), and each picture is what it
#              renders now: at least 99.8% of the pixels within 4/255
#              (tests/imgdiff.py; the same build gives the same bits, the
#              tolerance is for another compiler's rounding).  A scene or
#              renderer change that moves a picture fails here: run
#              `make docs` and commit the pictures.
set -u
cd "$(dirname "$0")/.."
. tests/lib.sh
SDFC=$(sdfc_bin "${1:-build}")
need python3
need_sdfc

DOC=docs/tutorial.md
temp_dir tmp
shopt -s nullglob
scenes=(examples/tutorial/*.sdf)
[ ${#scenes[@]} -gt 0 ] || { bad "no examples/tutorial/*.sdf"; summary t_tutorial; exit; }

# is_png FILE: FILE starts with the PNG signature.
is_png() { [ "$(head -c 8 "$1" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ]; }

# scenes
for s in "${scenes[@]}"; do
    name=$(basename "$s" .sdf)
    if "$SDFC" "$s" -o "$tmp/$name.png" --size 96x64 --quiet >"$tmp/render.out" 2>&1 \
        && is_png "$tmp/$name.png"; then
        ok "$s renders"
    else
        bad "$s renders: $(head -n 1 "$tmp/render.out")"
    fi
    expect_status "$s passes --check" 0 '' "$SDFC" --check "$s"
    case $name in
    *_broken)
        if grep -q 'warning: field.s gradient reaches' <<<"$output"; then
            ok "$s: --check warns about its bound"
        else
            bad "$s: --check gave no bound warning"; show_output
        fi ;;
    *)
        if [ -z "$output" ]; then ok "$s: --check is silent"
        else bad "$s: --check said something"; show_output; fi ;;
    esac
done

# commands
while IFS= read -r line; do
    case $line in
    'ok   '*) ok "${line#ok   }" ;;
    'FAIL '*) bad "${line#FAIL }" ;;
    *) echo "$line" ;;
    esac
done < <(python3 tests/doc_commands.py "$DOC" "$SDFC" 2>&1)

# excerpts
excerpts() {
    python3 - "$DOC" examples/tutorial/*.sdf <<'PY'
import sys
doc, scenes = sys.argv[1], sys.argv[2:]
have = {line.strip() for f in scenes for line in open(f, encoding='utf-8')}
inside, missing, blocks = False, 0, 0
for n, line in enumerate(open(doc, encoding='utf-8'), 1):
    if line.startswith('```'):
        inside = line.strip() == '```sdf'
        blocks += inside
    elif inside and line.strip() and line.strip() not in have:
        print(f'{doc}:{n}: not a line of any tutorial scene: {line.strip()}')
        missing += 1
print(f'{blocks} sdf blocks')
sys.exit(1 if missing or not blocks else 0)
PY
}
expect_status "every line of the tutorial's sdf blocks is in its scenes" 0 '' excerpts

# links
if [ -f "$DOC" ]; then
    while read -r f; do
        if [ -f "$f" ]; then ok "$DOC names $f, which exists"; else bad "$DOC names $f, which does not exist"; fi
    done < <(grep -oE 'examples/tutorial/[A-Za-z0-9_]+\.sdf' "$DOC" | sort -u)
    while read -r f; do
        if [ -f "docs/$f" ]; then ok "$DOC shows docs/$f, which exists"; else bad "$DOC shows docs/$f, which does not exist"; fi
    done < <(grep -oE '\(images/tutorial/[A-Za-z0-9_]+\.png\)' "$DOC" | tr -d '()' | sort -u)
    for s in "${scenes[@]}"; do
        name=$(basename "$s" .sdf)
        grep -q "$name\.sdf" "$DOC" || bad "$DOC never names $name.sdf"
        grep -q "(images/tutorial/$name\.png)" "$DOC" || bad "$DOC never shows images/tutorial/$name.png"
    done
else
    bad "$DOC does not exist"
fi

# pictures
if bash tests/tutorial_images.sh "$SDFC" "$tmp/pictures" >"$tmp/pictures.out" 2>&1; then
    ok "tests/tutorial_images.sh renders the pictures"
else
    bad "tests/tutorial_images.sh: $(tail -n 1 "$tmp/pictures.out")"
fi
want=$(cd "$tmp/pictures" && ls)
have=$(cd docs/images/tutorial 2>/dev/null && ls)
if [ "$want" = "$have" ]; then
    ok "docs/images/tutorial/ holds exactly the pictures make docs renders"
else
    bad "docs/images/tutorial/ holds [$(echo $have)], make docs renders [$(echo $want)]"
fi
for p in "$tmp"/pictures/*.png; do
    name=$(basename "$p")
    if [ ! -f "docs/images/tutorial/$name" ]; then continue; fi
    if out=$(python3 tests/imgdiff.py "docs/images/tutorial/$name" "$p" --tol 4 --min-frac 0.998 2>&1); then
        ok "docs/images/tutorial/$name is up to date ($out)"
    else
        bad "docs/images/tutorial/$name is not what make docs renders now ($out): run make docs"
    fi
done

summary t_tutorial
