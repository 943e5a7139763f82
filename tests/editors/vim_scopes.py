#!/usr/bin/env python3
"""vim_scopes.py VIM: the Vim syntax file (lang/editors/vim) against
tests/editors/scopes.txt, headless.

Opens each file of scopes.txt in `VIM -Nu NONE -es` with lang/editors/vim
first in 'runtimepath', `filetype on` and `syntax on` (so ftdetect/sdf.vim
must pick the file type), and asks synIDattr(synID(line, col, 1), 'name')
at each place.  Prints `ok   ...` or `FAIL ...` per place and per file
(the file type, and no error while loading the syntax), exits 1 when any
failed.  Run from the repository root.
"""
import os
import re
import subprocess
import sys
import tempfile

WORD = re.compile(r'\w')


def find_token(text, token, nth):
    """0-based column of the nth occurrence of token standing alone, or -1."""
    start = 0
    while True:
        i = text.find(token, start)
        if i < 0:
            return -1
        before = text[i - 1] if i > 0 else ' '
        after = text[i + len(token)] if i + len(token) < len(text) else ' '
        alone = not (WORD.match(token[0]) and WORD.match(before)) and \
            not (WORD.match(token[-1]) and WORD.match(after))
        if alone:
            nth -= 1
            if nth == 0:
                return i
        start = i + 1


def read_spec(path):
    spec = []
    with open(path, encoding='utf-8') as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith('#'):
                continue
            file, lno, token, scope, group = line.split()
            nth = 1
            m = re.fullmatch(r'(.+)@(\d+)', token)
            if m:
                token, nth = m.group(1), int(m.group(2))
            spec.append((n, file, int(lno), token, nth, scope, group))
    return spec


def main():
    vim = sys.argv[1] if len(sys.argv) > 1 else 'vim'
    spec = read_spec('tests/editors/scopes.txt')
    failed = 0
    files = sorted({s[1] for s in spec})
    with tempfile.TemporaryDirectory() as tmp:
        for file in files:
            places = []
            with open(file, encoding='utf-8') as f:
                lines = f.read().split('\n')
            for n, _f, lno, token, nth, _scope, group in (s for s in spec if s[1] == file):
                col = find_token(lines[lno - 1], token, nth)
                if col < 0:
                    print(f'FAIL scopes.txt:{n}: no {token!r} on {file}:{lno}')
                    failed += 1
                    continue
                places.append((n, lno, col + 1, token, group))
            out = os.path.join(tmp, 'out.txt')
            script = os.path.join(tmp, 'probe.vim')
            with open(script, 'w') as f:
                f.write('let s:out = ["filetype " . &filetype, "syntax " . get(b:, "current_syntax", "")]\n')
                for _n, lno, col, _t, _g in places:
                    f.write(f'call add(s:out, synIDattr(synID({lno}, {col}, 1), "name"))\n')
                f.write(f'call writefile(s:out, "{out}")\n')
            cmd = [vim, '-Nu', 'NONE', '-i', 'NONE', '-es',
                   '--cmd', 'set runtimepath^=' + os.path.abspath('lang/editors/vim'),
                   '--cmd', 'filetype on', '--cmd', 'syntax on',
                   '-c', 'source ' + script, '-c', 'qa!', file]
            run = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, timeout=60)
            if not os.path.exists(out):
                print(f'FAIL vim on {file}: exit {run.returncode}, no answer: '
                      + run.stdout.decode(errors='replace')[:300])
                failed += 1
                continue
            with open(out) as f:
                got = f.read().split('\n')
            os.remove(out)
            messages = run.stdout.decode(errors='replace').strip()
            if got[0] == 'filetype sdf' and got[1] == 'syntax sdf' and not messages:
                print(f'ok   vim: {file} is filetype sdf, its syntax loads without a message')
            else:
                print(f'FAIL vim: {file}: {got[0]}, {got[1]}, messages: {messages[:300]!r}')
                failed += 1
            for (n, lno, col, token, group), name in zip(places, got[2:]):
                if name == group:
                    print(f'ok   vim: {file}:{lno}:{col} {token} is {group}')
                else:
                    print(f'FAIL vim: {file}:{lno}:{col} {token} is {name or "(no group)"}, '
                          f'want {group} (scopes.txt:{n})')
                    failed += 1
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
