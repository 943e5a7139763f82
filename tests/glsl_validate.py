#!/usr/bin/env python3
"""glsl_validate.py OUT_DIR: the checks of tests/t_glsl_validate.sh.

OUT_DIR holds NAME.paste (the snippet; NAME@ENTRY when emitted with
--glsl-entry ENTRY), NAME.full and NAME.shadertoy.  For each snippet: the
paste-box contract (docs/glsl.md) that a compiler cannot see, then the snippet
wrapped as GLSL ES 1.00 and as ES 3.00; the full shader as it is; the
Shadertoy shader under a Shadertoy-like header.  glslangValidator runs once
per target and 40 files.  Prints one line per check: `ok NAME CHECK` or
`FAIL NAME CHECK: why`.
"""
import glob
import os
import re
import subprocess
import sys


def contract(text, entry):
    """The rules of the paste box a compiler does not check."""
    code = re.sub(r"//[^\n]*", "", text)
    errors = []
    for word in ("#version", "precision", "uniform", "#extension"):
        if word in code:
            errors.append("has " + word)
    if re.search(r"\bmain\s*\(", code):
        errors.append("defines main")
    if re.search(r"\bwhile\b", code):
        errors.append("has while")
    if re.search(r"%|<<|>>|[^&]&[^&]|[^|]\|[^|]|\^|~", code):
        errors.append("has an integer operator ES 1.00 lacks")
    top = r"^(?:struct\s+(\w+)|const\s+\w+\s+(\w+)|\w+\s+(\w+)\s*[(;=])"
    for m in re.finditer(top, code, re.M):
        name = next(g for g in m.groups() if g)
        if name not in (entry, "sdfColor") and not name.startswith("sdfc_"):
            errors.append("defines '%s' outside the sdfc_ prefix" % name)
    if not re.search(r"^float\s+%s\s*\(\s*vec3\s+\w+\s*\)" % re.escape(entry), code, re.M):
        errors.append("no float %s(vec3)" % entry)
    for m in re.finditer(r"(?<![\w.])\d+[eE][-+]?\d+", code):
        errors.append("float literal without a decimal point: " + m.group(0))
    return sorted(set(errors))


def main():
    out = sys.argv[1]
    results = []
    groups = {"es100": [], "es300": [], "full": [], "shadertoy": []}

    def wrap(kind, name, text):
        path = os.path.join(out, "%s.%s.frag" % (name, kind))
        with open(path, "w") as f:
            f.write(text)
        groups[kind].append((name, path))

    for path in sorted(glob.glob(os.path.join(out, "*.paste"))):
        name = os.path.basename(path)[:-len(".paste")]
        entry = name.split("@")[1] if "@" in name else "sdf"
        text = open(path).read()
        errs = contract(text, entry)
        if errs:
            results.append("FAIL %s contract: %s" % (name, "; ".join(errs)))
        else:
            results.append("ok %s contract" % name)
        colour = " + sdfColor(p)" if re.search(r"^vec3 sdfColor\(vec3 ", text, re.M) else ""
        value = "vec3(%s(p))%s" % (entry, colour)
        # what the page declares for it: each "// needs: DECL" line (docs/glsl.md)
        page = "".join(m + "\n" for m in re.findall(r"^// needs: (.*)$", text, re.M))
        text = page + text
        wrap("es100", name, "#version 100\nprecision highp float;\n" + text +
             "void main() { vec3 p = gl_FragCoord.xyz; gl_FragColor = vec4(%s, 1.0); }\n" % value)
        wrap("es300", name, "#version 300 es\nprecision highp float;\nout vec4 pageColor;\n" + text +
             "void main() { vec3 p = gl_FragCoord.xyz; pageColor = vec4(%s, 1.0); }\n" % value)
    for path in sorted(glob.glob(os.path.join(out, "*.full"))):
        name = os.path.basename(path)[:-len(".full")]
        text = open(path).read()
        # glslangValidator accepts an empty file: the shader must be whole
        if not text.startswith("#version 300 es\n") or not re.search(r"^void main\(\)", text, re.M):
            results.append("FAIL %s full: not a whole shader (#version 300 es, void main())" % name)
        wrap("full", name, text)
    for path in sorted(glob.glob(os.path.join(out, "*.shadertoy"))):
        name = os.path.basename(path)[:-len(".shadertoy")]
        text = open(path).read()
        if "#version" in text or "uniform" in text:
            results.append("FAIL %s shadertoy: has #version or uniform (Shadertoy adds its own)" % name)
        wrap("shadertoy", name, "#version 300 es\nprecision highp float;\nuniform vec3 iResolution;\n"
             "uniform float iTime;\nout vec4 shadertoyColor;\n" + text +
             "void main() { mainImage(shadertoyColor, gl_FragCoord.xy); }\n")

    for kind, items in groups.items():
        for i in range(0, len(items), 40):
            chunk = items[i:i + 40]
            files = [f for _, f in chunk]
            p = subprocess.run(["glslangValidator", "-S", "frag"] + files,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            errs, cur = {}, None
            for line in p.stdout.splitlines():
                if line.strip() in files:
                    cur = line.strip()
                elif "ERROR" in line and cur:
                    errs.setdefault(cur, []).append(line.strip())
            if p.returncode != 0 and not errs:
                errs[files[0]] = ["glslangValidator exited %d: %s" % (p.returncode, p.stdout[-300:])]
            for name, f in chunk:
                if f in errs:
                    results.append("FAIL %s %s: %s" % (name, kind, " ".join(errs[f][:2])))
                else:
                    results.append("ok %s %s" % (name, kind))
    print("\n".join(results))


if __name__ == "__main__":
    main()
