#!/usr/bin/env python3
"""names.py [--check]: writes the name lists of the editor grammars from
the compiler's own sources, so that a new keyword, builtin or stdlib name
reaches the editors.

    lang/lexer.re     the keywords ("let" { return TK_LET; } ...)
    src/sema.h        the builtins (the BUILTINS X-macro, B(NAME, name, min, max))
    stdlib/*.sdf      the standard library (top-level `fn NAME` and `let NAME`)

and writes them into
    lang/editors/vim/syntax/sdf.vim                   between "BEGIN names" and "END names"
    lang/editors/vscode/syntaxes/sdf.tmLanguage.json  the "match" of the repository
                                                      entries named below

Every keyword must have a category in KEYWORDS below: a keyword the lexer
gains without one is an error, so the grammars never miss it silently.
With --check nothing is written: exit 1 when a file is not what this
would write (tests/t_editors.sh), 0 when both are.  Python 3, stdlib only;
run from anywhere.
"""
import glob
import json
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))
VIM = os.path.join(ROOT, 'lang/editors/vim/syntax/sdf.vim')
TM = os.path.join(ROOT, 'lang/editors/vscode/syntaxes/sdf.tmLanguage.json')

# keyword -> (Vim group, TextMate scope)
CATEGORIES = {
    'include': ('sdfInclude', 'keyword.control.import.sdf'),
    'declaration': ('sdfKeyword', 'keyword.declaration.sdf'),
    'conditional': ('sdfConditional', 'keyword.control.conditional.sdf'),
    'repeat': ('sdfRepeat', 'keyword.control.loop.sdf'),
    'statement': ('sdfStatement', 'keyword.control.flow.sdf'),
    'boolean': ('sdfBoolean', 'constant.language.boolean.sdf'),
    'type': ('sdfType', 'storage.type.sdf'),
    'block': ('sdfBlock', 'keyword.other.block.sdf'),
}
KEYWORDS = {
    'import': 'include',
    'let': 'declaration', 'var': 'declaration', 'fn': 'declaration', 'sdf': 'declaration',
    'if': 'conditional', 'else': 'conditional',
    'for': 'repeat', 'in': 'repeat', 'break': 'repeat', 'continue': 'repeat',
    'return': 'statement',
    'true': 'boolean', 'false': 'boolean',
    'float': 'type', 'int': 'type', 'bool': 'type', 'vec2': 'type', 'vec3': 'type',
    'vec4': 'type', 'mat2': 'type', 'mat3': 'type', 'shape': 'type',
    'camera': 'block', 'light': 'block', 'render': 'block', 'scene': 'block',
}
# blocks whose body is a list of fields (scene takes an expression)
FIELD_BLOCKS = ['camera', 'light', 'render']


def read(path):
    with open(os.path.join(ROOT, path), encoding='utf-8') as f:
        return f.read()


def lexer_keywords():
    """The words of lang/lexer.re's rules `"word" { return TK_...; }`."""
    words = re.findall(r'^\s*"([a-z][a-z0-9_]*)"\s*\{\s*return TK_', read('lang/lexer.re'), re.M)
    if not words:
        sys.exit('names.py: no keyword rules found in lang/lexer.re')
    return words


def builtins():
    """(functions, values) of src/sema.h's BUILTINS: a value has max -1."""
    text = read('src/sema.h')
    m = re.search(r'#define BUILTINS\(B\)(.*?)\n\n', text, re.S)
    if not m:
        sys.exit('names.py: no BUILTINS X-macro in src/sema.h')
    body = re.sub(r'/\*.*?\*/', ' ', m.group(1), flags=re.S)
    funcs, values = [], []
    for name, _lo, hi in re.findall(r'\bB\(\s*[A-Z0-9_]+\s*,\s*([a-z0-9_]+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*\)', body):
        (values if hi == '-1' else funcs).append(name)
    if not funcs:
        sys.exit('names.py: no B(...) entries in BUILTINS')
    return funcs, values


def stdlib_names():
    """(functions, constants) defined at the top level of stdlib/*.sdf."""
    funcs, consts = [], []
    for path in sorted(glob.glob(os.path.join(ROOT, 'stdlib', '*.sdf'))):
        with open(path, encoding='utf-8') as f:
            text = f.read()
        funcs += re.findall(r'^fn\s+([A-Za-z_]\w*)', text, re.M)
        consts += re.findall(r'^let\s+([A-Za-z_]\w*)', text, re.M)
    return funcs, consts


def unique(names, drop=()):
    seen, out = set(drop), []
    for n in names:
        if n not in seen:
            seen.add(n)
            out.append(n)
    return out


def lists():
    kws = lexer_keywords()
    missing = [k for k in kws if k not in KEYWORDS]
    if missing:
        sys.exit('names.py: keyword(s) of lang/lexer.re without a category here: '
                 + ', '.join(missing) + ' (add them to KEYWORDS)')
    gone = [k for k in KEYWORDS if k not in kws]
    if gone:
        sys.exit('names.py: KEYWORDS lists word(s) lang/lexer.re no longer has: ' + ', '.join(gone))
    by_cat = {c: [k for k in kws if KEYWORDS[k] == c] for c in CATEGORIES}
    b_funcs, b_values = builtins()
    b_funcs = unique(b_funcs, drop=kws)           # float(), vec3(), ... are types
    s_funcs, s_consts = stdlib_names()
    s_funcs = unique(s_funcs, drop=kws + b_funcs)  # round: a builtin and a stdlib operator
    s_consts = unique(s_consts, drop=kws)
    return by_cat, b_funcs, b_values, s_funcs, s_consts


def wrap(prefix, words, width=78):
    lines, cur = [], prefix
    for w in words:
        if len(cur) + 1 + len(w) > width and cur != prefix:
            lines.append(cur)
            cur = '      \\ ' + w
        else:
            cur += ' ' + w
    lines.append(cur)
    return lines


def vim_match(group, words):
    """A Vim match for any of words followed by '(' (so that `color:` in a block stays a field)."""
    out, cur = [], []
    for w in words:                       # several lines, each short
        cur.append(w)
        if len(cur) == 8:
            out.append(cur)
            cur = []
    if cur:
        out.append(cur)
    return ['syn match   %s "\\<\\%%(%s\\)\\ze\\s*("' % (group, '\\|'.join(c)) for c in out]


def vim_section(by_cat, b_funcs, b_values, s_funcs, s_consts):
    out = ['" BEGIN names (lang/editors/names.py)']
    for cat, (group, _scope) in CATEGORIES.items():
        extra = ' nextgroup=sdfBlockBody skipwhite skipnl' if cat == 'block' else ''
        out += wrap('syn keyword %s%s' % (group, extra), by_cat[cat])
    out += vim_match('sdfBuiltin', b_funcs)
    out += wrap('syn keyword sdfBuiltinValue', b_values)
    out += vim_match('sdfStdlib', s_funcs)
    out += wrap('syn keyword sdfStdlibConst', s_consts)
    out.append('" END names')
    return out


def write_vim(sections, check):
    text = read(VIM)
    m = re.search(r'^" BEGIN names.*?^" END names$', text, re.S | re.M)
    if not m:
        sys.exit('names.py: no BEGIN/END names lines in ' + VIM)
    new = text[:m.start()] + '\n'.join(sections) + text[m.end():]
    return update(VIM, text, new, check)


def alternation(words):
    return '|'.join(re.escape(w) for w in words)


def write_tm(by_cat, b_funcs, b_values, s_funcs, s_consts, check):
    text = read(TM)
    grammar = json.loads(text)
    repo = grammar['repository']
    for cat, (_group, scope) in CATEGORIES.items():
        entry = repo['keyword-' + cat]
        entry['name'] = scope
        entry['match'] = '\\b(?:%s)\\b' % alternation(by_cat[cat])
    repo['builtin-function']['match'] = '\\b(?:%s)\\b(?=\\s*\\()' % alternation(b_funcs)
    repo['builtin-value']['match'] = '\\b(?:%s)\\b' % alternation(b_values)
    repo['stdlib-function']['match'] = '\\b(?:%s)\\b(?=\\s*\\()' % alternation(s_funcs)
    repo['stdlib-constant']['match'] = '\\b(?:%s)\\b' % alternation(s_consts)
    repo['block']['begin'] = '\\b(%s)\\s*(\\{)' % alternation(FIELD_BLOCKS)
    new = json.dumps(grammar, indent=2, ensure_ascii=False) + '\n'
    return update(TM, text, new, check)


def update(path, old, new, check):
    rel = os.path.relpath(path, ROOT)
    if old == new:
        return True
    if check:
        print('names.py: %s is out of date: run python3 lang/editors/names.py' % rel)
        return False
    with open(path, 'w', encoding='utf-8') as f:
        f.write(new)
    print('names.py: wrote ' + rel)
    return True


def main():
    check = sys.argv[1:] == ['--check']
    if sys.argv[1:] and not check:
        print('usage: names.py [--check]', file=sys.stderr)
        return 2
    by_cat, b_funcs, b_values, s_funcs, s_consts = lists()
    ok = write_vim(vim_section(by_cat, b_funcs, b_values, s_funcs, s_consts), check)
    ok = write_tm(by_cat, b_funcs, b_values, s_funcs, s_consts, check) and ok
    if check and ok:
        print('names.py: the editor grammars list %d keywords, %d builtins, %d stdlib names'
              % (len(KEYWORDS), len(b_funcs) + len(b_values), len(s_funcs) + len(s_consts)))
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
