#!/usr/bin/env python3
"""doc_commands.py DOC.md SDFC: runs the commands a document shows, and
compares what they print with what the document says they print.

The convention (docs/tutorial.md): in a fenced block whose info string is
`console`, a line starting with `$ ` is a command; the lines after it, up
to the next command or the end of the block, are its output (stdout and
stderr together). In the output, a line `...` stands for any number of
lines (none included), and a line ending in `...` matches any line that
starts with the text before it. Every other line must match exactly
(trailing spaces aside). Blocks with another info string are not run.

Each command runs under `bash -o pipefail -c` in a temporary folder, one
per block (so a command may read what the one before it wrote), that holds
a link to the repository's `examples/`, with `sdfc` on the PATH
linked to SDFC, so that `-o out.png` writes nothing into the repository.
Prints one line per command, `ok   DOC:LINE: COMMAND` or `FAIL DOC:LINE:
COMMAND: why` followed by the difference, and exits 1 when any failed, 2
on bad usage.
"""
import os
import subprocess
import sys
import tempfile


def commands(path):
    """Yields (block, line number, command, expected output lines) of the
    console blocks, block the line number of the block's fence."""
    with open(path, encoding='utf-8') as f:
        lines = f.read().split('\n')
    fence, info, current, block = None, None, None, 0
    for n, line in enumerate(lines, 1):
        if fence is None:
            stripped = line.lstrip()
            if stripped.startswith('```'):
                fence = stripped[:len(stripped) - len(stripped.lstrip('`'))]
                info = stripped[len(fence):].strip()
                block = n
            continue
        if line.strip() == fence:
            if current:
                yield current
            fence, info, current = None, None, None
            continue
        if info != 'console':
            continue
        if line.startswith('$ '):
            if current:
                yield current
            current = (block, n, line[2:], [])
        elif current:
            current[3].append(line.rstrip())


def line_matches(want, got):
    if want.endswith('...') and want != '...':
        return got.startswith(want[:-3])
    return want == got


def matches(want, got):
    """True when the lines got fit the pattern want (`...` lines as wildcards)."""
    memo = {}

    def fit(i, j):
        if (i, j) in memo:
            return memo[(i, j)]
        if i == len(want):
            r = j == len(got)
        elif want[i] == '...':
            r = any(fit(i + 1, k) for k in range(j, len(got) + 1))
        else:
            r = j < len(got) and line_matches(want[i], got[j]) and fit(i + 1, j + 1)
        memo[(i, j)] = r
        return r
    return fit(0, 0)


def main():
    if len(sys.argv) != 3:
        print('usage: doc_commands.py DOC.md SDFC', file=sys.stderr)
        return 2
    doc, sdfc = sys.argv[1], os.path.abspath(sys.argv[2])
    root = os.getcwd()
    failed = 0
    found = list(commands(doc))
    if not found:
        print(f'FAIL {doc}: no command in a console block')
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        bindir = os.path.join(tmp, 'bin')
        os.mkdir(bindir)
        os.symlink(sdfc, os.path.join(bindir, 'sdfc'))
        env = dict(os.environ, PATH=bindir + os.pathsep + os.environ.get('PATH', ''))
        work = {}
        for block, n, cmd, want in found:
            while want and want[-1] == '':
                want.pop()
            if block not in work:
                work[block] = tempfile.mkdtemp(dir=tmp)
                os.symlink(os.path.join(root, 'examples'), os.path.join(work[block], 'examples'))
            try:
                run = subprocess.run(['bash', '-o', 'pipefail', '-c', cmd], cwd=work[block], env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, timeout=600)
            except subprocess.TimeoutExpired:
                print(f'FAIL {doc}:{n}: {cmd}: timed out')
                failed += 1
                continue
            got = run.stdout.decode('utf-8', 'replace').split('\n')
            got = [g.rstrip() for g in got]
            while got and got[-1] == '':
                got.pop()
            if run.returncode != 0:
                print(f'FAIL {doc}:{n}: {cmd}: exit {run.returncode}')
            elif not matches(want, got):
                print(f'FAIL {doc}:{n}: {cmd}: the output differs from the document')
            else:
                print(f'ok   {doc}:{n}: {cmd}')
                continue
            failed += 1
            print('     the document:')
            for w in want:
                print('     | ' + w)
            print('     got:')
            for g in got[:60]:
                print('     | ' + g)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
