#!/usr/bin/env python3
"""mutate.py BUILD_DIR [N]: robustness of the front end on broken input.

Makes N files (default 5000) from examples/*.sdf by cutting, duplicating,
swapping, replacing and inserting tokens (a crude tokenizer), now and then
truncating the text or dropping in a stray byte, all from a seeded PRNG
(MUTATE_SEED, default 1: file i is the same on every run).  Runs
`sdfc --check FILE` on each, on 2 workers, with a time limit, and fails when
a run
  - dies by a signal or runs out of time,
  - exits with a status other than 0 or 1 (a sanitizer report exits 86-88),
  - exits 1 without a `file:line:col: error:` diagnostic,
  - prints a diagnostic on its own file outside the file's lines,
  - exits 0 with an error, or with anything on stderr that looks like a
    crash (sanitizer report, assertion, internal error).
Failing inputs are kept in BUILD_DIR/mutate-failures/ to reproduce them.
"""

import concurrent.futures
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile

TOKEN = re.compile(r"""
    //[^\n]*                                  # line comment
  | /\*.*?\*/                                 # block comment
  | "(?:[^"\\\n]|\\.)*"                       # string
  | (?:\d+\.(?!\.)\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?   # number
  | [A-Za-z_]\w*                              # name or keyword
  | \.\.|->|[=!<>+\-*/]=|&&|\|\|              # two-character operators
  | \S                                        # anything else, one character
""", re.X | re.S)

NUMBER = re.compile(r"(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?")
NAME = re.compile(r"[A-Za-z_]\w*")
# Numbers that make degenerate shapes, huge or tiny values, loop bounds.
EDGE_NUMBERS = ["0", "0.0", "1e-30", "1e30", "1e38", "3.5e38", "1e-45", "100000",
                "0.000001", "360", "720", "2147483647", "4294967296", "64"]
DIAG = re.compile(r"^(.+?):(\d+):(\d+): error: ", re.M)
CRASH = re.compile(r"AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer"
                   r"|runtime error:|Assertion .* failed|internal error|Segmentation fault"
                   r"|stack overflow|double free|free\(\): |malloc\(\): |corrupted|Aborted"
                   r"|core dumped", re.I)
STRAY_BYTES = [b"\0", b"\xff", b"\xc3", b"\n", b"\"", b"/*", b"{", b"}", b"(", b")",
               b"[", b"]", b";", b"\\", b"\t", b"\r", b"1e99999", b"1e-99999",
               b"999999999999999999999", b"0.", b"..", b"\x7f", b"\xe2\x80\x8b"]


def tokenize(text):
    """The text as a list of (whitespace before, token); the tail last."""
    out, pos = [], 0
    for m in TOKEN.finditer(text):
        out.append((text[pos:m.start()], m.group(0)))
        pos = m.end()
    out.append((text[pos:], ""))
    return out


def mutate(rng, toks, pool):
    """Applies 1 to 3 token-level mutations to a copy of toks."""
    pool_numbers = [t for t in pool if NUMBER.fullmatch(t)] or ["1"]
    pool_names = [t for t in pool if NAME.fullmatch(t)] or ["x"]
    toks = list(toks[:-1])
    for _ in range(rng.randint(1, 3)):
        if not toks:
            toks.append((" ", rng.choice(pool)))
            continue
        i = rng.randrange(len(toks))
        k = rng.choice([1, 1, 1, 2, 3, 5])
        op = rng.choice([0, 1, 2, 3, 4, 5, 6, 7, 7, 7])
        if op == 0:                                   # cut a run of tokens
            del toks[i:i + k]
        elif op == 1:                                 # duplicate a run
            toks[i:i] = toks[i:i + k]
        elif op == 2:                                 # swap two tokens
            j = rng.randrange(len(toks))
            toks[i], toks[j] = (toks[i][0], toks[j][1]), (toks[j][0], toks[i][1])
        elif op == 3:                                 # replace by a token seen elsewhere
            toks[i] = (toks[i][0], rng.choice(pool))
        elif op == 7:                                 # same kind: name by name, number by number
            t = toks[i][1]
            if NUMBER.fullmatch(t):
                toks[i] = (toks[i][0], rng.choice(pool_numbers + EDGE_NUMBERS))
            elif NAME.fullmatch(t):
                toks[i] = (toks[i][0], rng.choice(pool_names))
        elif op == 4:                                 # insert a token seen elsewhere
            toks.insert(i, (" ", rng.choice(pool)))
        elif op == 5:                                 # move a run elsewhere
            run = toks[i:i + k]
            del toks[i:i + k]
            j = rng.randrange(len(toks) + 1)
            toks[j:j] = run
        else:                                         # cut the file short
            del toks[i:]
    return "".join(ws + t for ws, t in toks) + "\n"


def make_case(seed, i, sources, pool):
    rng = random.Random(seed * 1000003 + i)
    name, toks = rng.choice(sources)
    data = mutate(rng, toks, pool).encode()
    if rng.random() < 0.1:                            # a stray byte somewhere
        at = rng.randrange(len(data) + 1)
        data = data[:at] + rng.choice(STRAY_BYTES) + data[at:]
    return name, data


def check(sdfc, path, data, limit):
    """(exit status, None when the run is acceptable, else (kind, why))."""
    try:
        p = subprocess.run([sdfc, "--check", path], stdin=subprocess.DEVNULL,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           timeout=limit)
    except subprocess.TimeoutExpired:
        return None, ("timeout", "no exit within %g s" % limit)
    err = p.stderr.decode("utf-8", "replace")
    return p.returncode, judge(p.returncode, err, path, data)


def judge(rc, err, path, data):
    """None when exit status rc with stderr err is acceptable, else (kind, why)."""
    first = err.strip().splitlines()[:1]
    first = first[0][:160] if first else "(empty stderr)"
    if rc < 0:
        return "signal", "killed by signal %d: %s" % (-rc, first)
    if rc not in (0, 1):
        return "status", "exit status %d: %s" % (rc, first)
    if CRASH.search(err):
        return "crash", "exit %d, stderr looks like a crash: %s" % (
            rc, CRASH.search(err).group(0))
    diags = DIAG.findall(err)
    if rc == 1 and not diags:
        return "nodiag", "exit 1 without file:line:col: error: %s" % first
    if rc == 0 and diags:
        return "errexit0", "exit 0 but printed an error: %s" % first
    lines = data.split(b"\n")
    for f, line, col in diags:
        line, col = int(line), int(col)
        if f != path:
            continue
        if not (1 <= line <= len(lines) and 1 <= col <= len(lines[line - 1]) + 2):
            return "location", "error at %d:%d outside the file (%d lines): %s" % (
                line, col, len(lines), first)
    return None


def main():
    if len(sys.argv) < 2:
        print("usage: tests/mutate.py BUILD_DIR [N]", file=sys.stderr)
        return 2
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    build = os.path.abspath(sys.argv[1])
    count = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    seed = int(os.environ.get("MUTATE_SEED", "1"))
    sanitize = os.environ.get("SDFC_SANITIZE") == "1"
    limit = 15.0 if sanitize else 5.0
    sdfc = os.environ.get("SDFC") or os.path.join(build, "sdfc")
    if not os.access(sdfc, os.X_OK):
        print("FAIL: no binary %s" % sdfc)
        return 1

    exdir = os.path.join(root, "examples")
    names = sorted(f for f in os.listdir(exdir) if f.endswith(".sdf")) if os.path.isdir(exdir) else []
    if not names:
        print("skip: no examples/*.sdf yet")
        return 1 if os.environ.get("CI") == "true" else 77
    sources = []
    for n in names:
        with open(os.path.join(exdir, n), encoding="utf-8") as fh:
            sources.append((n, tokenize(fh.read())))
    pool = sorted({t for _, toks in sources for _, t in toks if t})

    work = tempfile.mkdtemp(prefix="sdfc-mutate-")
    keep = os.path.join(build, "mutate-failures")
    shutil.rmtree(keep, ignore_errors=True)
    # The examples beside the mutants, so that relative imports still resolve.
    for n in names:
        shutil.copy(os.path.join(exdir, n), work)

    def one(i):
        src, data = make_case(seed, i, sources, pool)
        path = os.path.join(work, "mut_%05d.sdf" % i)
        with open(path, "wb") as fh:
            fh.write(data)
        rc, res = check(sdfc, path, data, limit)
        if res is None:
            os.unlink(path)
        return i, src, path, rc, res

    tally = {"ok": 0}
    failures = []
    status = {0: 0, 1: 0}
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool_exec:
            for i, src, path, rc, res in pool_exec.map(one, range(count)):
                status[rc] = status.get(rc, 0) + 1
                if res is None:
                    tally["ok"] += 1
                    continue
                tally[res[0]] = tally.get(res[0], 0) + 1
                failures.append((i, src, path, res[1]))
                os.makedirs(keep, exist_ok=True)
                shutil.copy(path, keep)
    finally:
        shutil.rmtree(work, ignore_errors=True)

    for i, src, path, why in failures[:15]:
        print("FAIL mut_%05d.sdf (from %s): %s" % (i, src, why))
    if failures:
        print("inputs kept in %s; rerun one with: %s --check %s/mut_NNNNN.sdf" % (keep, sdfc, keep))
    parts = ", ".join("%s %d" % (k, v) for k, v in sorted(tally.items()) if k != "ok")
    print("exit 0: %d, exit 1: %d, other: %d" % (
        status.get(0, 0), status.get(1, 0), count - status.get(0, 0) - status.get(1, 0)))
    print("mutate: %d files from %d examples (seed %d), %d ok, %d failed%s" % (
        count, len(names), seed, tally["ok"], len(failures), " (" + parts + ")" if parts else ""))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
