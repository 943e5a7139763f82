#!/usr/bin/env python3
"""drive.py SDFC CASE.in [--update]: one golden REPL session.

Copies every tests/repl/*.sdf into a fresh folder, starts
`SDFC --repl [SCENE]` there with stdin and stdout on pipes (so: not a
terminal, no prompt) and feeds it CASE.in line by line.  The session's
whole output must equal CASE.out byte for byte.

Lines of CASE.in the driver reads itself (never sent to sdfc):
  // scene: NAME.sdf      (first line) the scene argument; none without it
  !SHELL COMMAND          wait until sdfc has answered everything sent so
                          far, then run the command in the session's folder
                          (to change the scene file before a :reload)
Waiting works by sending the number 7777777.5 and reading up to its echo,
which is then left out of the recorded output.

Exit status 0 when the output matches; 1 with a diff otherwise.
--update writes CASE.out from what sdfc printed.
"""
import difflib
import glob
import os
import shutil
import subprocess
import sys
import queue
import tempfile
import threading

MARK_IN = "7777777.5"
MARK_OUT = "7777777.5"   # %.9g of 7777777.5 as a float
SYNC_WAIT_S = 60


def main():
    sdfc, case = os.path.abspath(sys.argv[1]), sys.argv[2]
    update = "--update" in sys.argv[3:]
    here = os.path.dirname(os.path.abspath(case))
    with open(case) as f:
        lines = f.read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    scene = []
    if lines and lines[0].startswith("// scene:"):
        scene = [lines[0].split(":", 1)[1].strip()]
    work = tempfile.mkdtemp(prefix="sdfc-repl-")
    try:
        for sdf in glob.glob(os.path.join(here, "*.sdf")):
            shutil.copy(sdf, work)
        env = dict(os.environ, HOME=work)
        proc = subprocess.Popen([sdfc, "--repl"] + scene, cwd=work, env=env,
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, bufsize=1)
        # A thread reads sdfc's output lines into a queue, so that waiting
        # for the sync mark can give up (an answer that never comes).
        lines_out = queue.Queue()

        def reader():
            for got in proc.stdout:
                lines_out.put(got)
            lines_out.put(None)
        threading.Thread(target=reader, daemon=True).start()
        out = []
        for line in lines:
            if line.startswith("!"):
                proc.stdin.write(MARK_IN + "\n")
                proc.stdin.flush()
                while True:
                    try:
                        got = lines_out.get(timeout=SYNC_WAIT_S)
                    except queue.Empty:
                        proc.kill()
                        print("FAIL %s: no answer to the sync mark in %d s" % (case, SYNC_WAIT_S))
                        return 1
                    if got is None:
                        print("FAIL %s: sdfc ended before the sync mark" % case)
                        return 1
                    if got.rstrip("\n") == MARK_OUT:
                        break
                    out.append(got)
                subprocess.run(line[1:], shell=True, cwd=work, check=True)
            else:
                proc.stdin.write(line + "\n")
                proc.stdin.flush()
        proc.stdin.close()
        status = proc.wait(timeout=SYNC_WAIT_S * 2)
        while True:
            got = lines_out.get(timeout=SYNC_WAIT_S)
            if got is None:
                break
            out.append(got)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    text = "".join(out)
    if status != 0:
        text += "[exit status %d]\n" % status
    expected_path = case[:-3] + ".out"
    if update:
        with open(expected_path, "w") as f:
            f.write(text)
        return 0
    try:
        with open(expected_path) as f:
            expected = f.read()
    except FileNotFoundError:
        print("FAIL %s: no %s" % (case, expected_path))
        return 1
    if text == expected:
        return 0
    print("FAIL %s: output differs from %s" % (case, os.path.basename(expected_path)))
    sys.stdout.writelines(difflib.unified_diff(
        expected.splitlines(True), text.splitlines(True), "expected", "got"))
    return 1


if __name__ == "__main__":
    sys.exit(main())
