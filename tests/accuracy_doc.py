#!/usr/bin/env python3
"""accuracy_doc.py CSV_DIR SIZE THREADS: docs/accuracy.md from the CSVs of
`sdfc --accuracy` that tests/accuracy.sh (make accuracy) wrote.

For every knob: per value, the median over the scenes of the frame time
relative to the scene's default row and of each error; the knee of each
scene (the cheapest value whose errors are all within the tolerance below
of the best value's); where the default sits.  Then one table per scene.
Every number printed here is read from the CSVs.
"""
import csv
import os
import statistics
import sys

csv_dir, size, threads = sys.argv[1], sys.argv[2], sys.argv[3]
DEFAULTS = {"eps": "0.5", "refine": "0.01", "max_steps": "256", "relax": "1",
            "normals": "central", "precision": "float"}
# "within a stated distance of the best error": the knee tolerances
TOL = {"color_p99": 1.0, "wrong_pct": 0.05, "stuck_pct": 0.05, "depth_p99_px": 0.05,
       "normal_p99_deg": 0.05}
ERR = ["stuck_pct", "wrong_pct", "depth_p99_px", "normal_p99_deg", "color_p99"]

scenes = {}
for f in sorted(os.listdir(csv_dir)):
    if f.endswith(".csv"):
        with open(os.path.join(csv_dir, f)) as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            for k in ["time_ms", "evals_per_px"] + ERR:
                r[k] = float(r[k])
        scenes[f[:-4]] = rows


def label(name):
    return ("tests/hard/%s.sdf" % name[5:]) if name.startswith("hard_") else ("examples/%s.sdf" % name)


def knee(rows):
    """The cheapest row whose every error is within TOL of the best."""
    best = {e: min(r[e] for r in rows) for e in ERR}
    ok = [r for r in rows if all(r[e] <= best[e] + TOL[e] for e in ERR)]
    return min(ok, key=lambda r: r["time_ms"]) if ok else None


knobs = []
for rows in scenes.values():
    for r in rows:
        if r["knob"] != "default" and r["knob"] not in knobs:
            knobs.append(r["knob"])

out = []
p = out.append
p("# What accuracy costs in time")
p("")
p("Every figure on this page comes from `make accuracy` (`tests/accuracy.sh`), which runs")
p("`sdfc --accuracy SCENE --size %s --threads %s --format csv` on every example and every" % (size, threads))
p("hard case (`tests/hard/`), and `tests/accuracy_doc.py`, which writes this page from the CSVs.")
p("What each column means: [cli.md](cli.md#--accuracy-what-accuracy-costs-in-time) and")
p("`src/accuracy.h`; the reference: [rendering.md](rendering.md#the-reference). Times are")
p("frame times on one thread of the machine that ran it (the faster of two renders), so")
p("compare them within a table; the errors are exact counts and do not depend on the machine.")
p("One speed knob is not here: `--no-prune` (every evaluation on the whole tape, not the tape")
p("pruned per cell of space) changes no pixel, only the time ([performance.md](performance.md#pruning)).")
p("")
p("The knee of a knob on a scene is its cheapest value whose errors are all within a stated")
p("distance of the best value's: %s." % ", ".join("%s + %g" % (e, TOL[e]) for e in ERR))
p("")
p("## The knobs, over %d scenes" % len(scenes))
p("")
for k in knobs:
    values = []
    for rows in scenes.values():
        for r in rows:
            if r["knob"] == k and r["value"] not in values:
                values.append(r["value"])
    p("### `%s`" % k)
    p("")
    p("| value | time / default (median) | evals/px (median) | stuck % (max) | wrong % (max) | depth p99 px (median) | normal p99 ° (median) | colour p99 (median) | knee on |")
    p("|---|---|---|---|---|---|---|---|---|")
    knees = {}
    nscenes = 0
    for name, rows in scenes.items():
        kr = [r for r in rows if r["knob"] == k]
        if not kr:
            continue
        nscenes += 1
        kn = knee(kr)
        if kn:
            knees[kn["value"]] = knees.get(kn["value"], 0) + 1
    for v in values:
        sel = []
        for rows in scenes.values():
            d = next(r for r in rows if r["knob"] == "default")
            for r in rows:
                if r["knob"] == k and r["value"] == v:
                    sel.append((r, d))
        if not sel:
            continue
        med = lambda f: statistics.median(f(r, d) for r, d in sel)
        mx = lambda f: max(f(r, d) for r, d in sel)
        p("| %s%s | %.2f | %.1f | %.3f | %.3f | %.3g | %.3g | %g | %d of %d |" % (
            v, " (default)" if DEFAULTS.get(k) == v else "",
            med(lambda r, d: r["time_ms"] / d["time_ms"] if d["time_ms"] > 0 else 1),
            med(lambda r, d: r["evals_per_px"]), mx(lambda r, d: r["stuck_pct"]),
            mx(lambda r, d: r["wrong_pct"]), med(lambda r, d: r["depth_p99_px"]),
            med(lambda r, d: r["normal_p99_deg"]), med(lambda r, d: r["color_p99"]),
            knees.get(v, 0), nscenes))
    dv = DEFAULTS.get(k)
    if dv is not None:
        top = max(knees.items(), key=lambda kv: kv[1])[0] if knees else None
        p("")
        p("The default `%s` is the knee on %d of %d scenes; the most common knee is `%s` (%d)." % (
            dv, knees.get(dv, 0), nscenes, top, knees.get(top, 0)))
    p("")

def stat(k, v, field, how):
    vals = []
    for rows in scenes.values():
        d = next(r for r in rows if r["knob"] == "default")
        for r in rows:
            if r["knob"] == k and r["value"] == v:
                vals.append(r["time_ms"] / d["time_ms"] if field == "ratio" else r[field])
    return (statistics.median(vals) if how == "median" else max(vals)) if vals else float("nan")


def knee_count(k, v):
    n = 0
    for rows in scenes.values():
        kr = [r for r in rows if r["knob"] == k]
        kn = knee(kr) if kr else None
        n += kn is not None and kn["value"] == v
    return n


p("## The defaults, decided")
p("")
p("What the tables above say about each default, and what was done (the numbers are this")
p("page's):")
p("")
p("- `eps` 0.5 stays. With the silhouette refinement the cone only decides where refining")
p("  starts, so a wider one is cheaper (eps 2: median time %.2f of the default, the knee on"
  % stat("eps", "2", "ratio", "median"))
p("  %d scenes), but the cone also sets the offset of shadow and reflection rays (twice the"
  % knee_count("eps", "2"))
p("  cone), and there eps 2 costs up to %g levels of colour error (0.5: %g)."
  % (stat("eps", "2", "color_p99", "max"), stat("eps", "0.5", "color_p99", "max")))
rk = {v: knee_count("refine", v) for v in ("off", "0.1", "0.05", "0.01", "0.002")}
p("- `refine` 0.01 stays (the knee on %d scenes; %s) because it is what the tests prove (0.01"
  % (rk["0.01"], ", ".join("%s on %d" % (v, n) for v, n in rk.items() if v != "0.01")))
p("  pixel: `tests/t_silhouettes.sh`), and 0.002 leaves up to %.3f%% of the rays stuck (0.01: %.3f%%)"
  % (stat("refine", "0.002", "stuck_pct", "max"), stat("refine", "0.01", "stuck_pct", "max")))
p("  for a median time of %.2f. `off` (the old hit at the cone) is cheaper (%.2f) but has up to"
  % (stat("refine", "0.002", "ratio", "median"), stat("refine", "off", "ratio", "median")))
p("  %.2f%% wrong pixels and a median depth error of %.3g px." % (stat("refine", "off", "wrong_pct", "max"),
                                                               stat("refine", "off", "depth_p99_px", "median")))
p("- `max_steps` 256 stays: 128 is the knee on %d scenes but leaves up to %.2f%% of the rays"
  % (knee_count("max_steps", "128"), stat("max_steps", "128", "stuck_pct", "max")))
p("  stuck; 256 leaves at most %.3f%% at a median time ratio of %.2f."
  % (stat("max_steps", "256", "stuck_pct", "max"), stat("max_steps", "256", "ratio", "median")))
p("- `relax` 1 stays, though the data points to 1.2 (the knee on %d scenes, median time %.2f):"
  % (knee_count("relax", "1.2"), stat("relax", "1.2", "ratio", "median")))
p("  a relaxed step aimed straight at a surface overshoots and is taken again, so the REPL's")
p("  `:trace`, which teaches the march step by step, would open every head-on ray with a")
p("  failed step; a scene that wants it says `render { relax: 1.2; }`.")
p("- `normals` central stays: `dual` has the smallest normal error (median %.3g° against %.3g°)"
  % (stat("normals", "dual", "normal_p99_deg", "median"), stat("normals", "central", "normal_p99_deg", "median")))
p("  but costs %.2f of the time; `forward` is the cheapest (%.2f) with up to %g levels of colour error."
  % (stat("normals", "dual", "ratio", "median"), stat("normals", "forward", "ratio", "median"),
     stat("normals", "forward", "color_p99", "max")))
p("- `precision` float stays: double costs %.2f of the time for no error the tables can see;"
  % stat("precision", "double", "ratio", "median"))
p("  far from the origin the renderer switches to double by itself (rendering.md).")
p("")

p("## The default settings on the hard cases")
p("")
p("The `default` row of every hard case, against the gates of `tests/hard/README.md`")
p("(stuck < 0.1 %, wrong < 0.2 %, depth p99 < 0.1 px, normal p99 < 0.1°):")
p("")
p("| scene | time ms | evals/px | stuck % | wrong % | depth p99 px | normal p99 ° | colour p99 | gates |")
p("|---|---|---|---|---|---|---|---|---|")
for name, rows in scenes.items():
    if not name.startswith("hard_"):
        continue
    d = next(r for r in rows if r["knob"] == "default")
    ok = d["stuck_pct"] < 0.1 and d["wrong_pct"] < 0.2 and d["depth_p99_px"] < 0.1 and d["normal_p99_deg"] < 0.1
    p("| %s | %.1f | %.1f | %.3f | %.3f | %.3g | %.3g | %g | %s |" % (
        label(name), d["time_ms"], d["evals_per_px"], d["stuck_pct"], d["wrong_pct"],
        d["depth_p99_px"], d["normal_p99_deg"], d["color_p99"], "pass" if ok else "FAIL"))
p("")

p("## Plots")
p("")
p("For each example and knob, the colour error's p99 against the frame time, each point")
p("labelled with its value, the Pareto front drawn through (`sdfc --accuracy --plot`).")
p("")
for name in scenes:
    if name.startswith("hard_"):
        continue
    d = os.path.join("docs", "images", "accuracy", name)
    if not os.path.isdir(d):
        continue
    imgs = sorted(f for f in os.listdir(d) if f.endswith(".png"))
    p("- `%s`: %s" % (label(name), ", ".join("[%s](images/accuracy/%s/%s)" % (f[:-4], name, f) for f in imgs)))
p("")
for name in ("smooth", "twist"):
    for k in ("eps", "refine", "normals"):
        f = os.path.join("docs", "images", "accuracy", name, k + ".png")
        if os.path.exists(f):
            p("![%s: %s](images/accuracy/%s/%s.png)" % (name, k, name, k))
            p("")

p("## Every scene")
p("")
for name, rows in scenes.items():
    p("### `%s`" % label(name))
    p("")
    p("| knob | value | time ms | evals/px | stuck % | wrong % | depth p99 px | normal p99 ° | colour p99 |")
    p("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        p("| %s | %s | %.1f | %.2f | %.3f | %.3f | %.3g | %.3g | %g |" % (
            r["knob"], r["value"], r["time_ms"], r["evals_per_px"], r["stuck_pct"], r["wrong_pct"],
            r["depth_p99_px"], r["normal_p99_deg"], r["color_p99"]))
    p("")
print("\n".join(out))
