#!/usr/bin/env python3
"""gen.py SEED N OUTDIR [K]: a corpus of valid sdfc programs (tests/t_corpus.sh).

Writes OUTDIR/c_SEED_K.sdf for K = 0..N-1 (only program K when K is given).
Program K depends only on SEED and K (its own PRNG, seeded from both), so
`gen.py SEED K+1 DIR K` rewrites exactly the program a corpus run named, and
the same seed always gives byte-identical files.

The programs are drawn from a small type-directed grammar over the language
(docs/language.md) and the stdlib (stdlib/core.sdf, stdlib/noise.sdf), not
from templates: expressions are typed float / vec2 / vec3 / int / bool /
shape, and each carries what the generator knows of it:

  - a compile-time flag (shape parameters and loop bounds must be constant;
    a value that depends on the point may not choose or size a shape),
  - an interval for its value, so that every stdlib `require` holds (radii
    >= 0, round_cone's |r1 - r2| < h, ...) and no sqrt/log/acos leaves its
    domain,
  - a bound on the length of its gradient in the point, so that every
    `sdf(p) { }` literal declares a Lipschitz bound that holds
    (`.lipschitz(L)` when L > 1), and
  - for distances and shapes, whether they are bounded and a radius about
    the origin, so that the scene is intersected with a box when it is not
    bounded and stays near the origin, where the default camera looks.

Besides the stdlib primitives, operators and methods, point functions,
shape functions, loops, if/else, ternaries, swizzles and built-in math, the
grammar favours what users write after IQ's articles: shapes built and
applied inside field bodies (`sphere(1)(p)`, `ball(0.5)(p)`, shape lets in
bodies, shapes sized by the loop counter or by function parameters), the
min of applied shapes over a loop, `smin(a(p), b(p - c), k)`.

Some compile-time numbers move with `time` (a shape's size, a blend
radius; docs/language.md "Time"), so the GLSL of numbers over sdfc_time is
cross-checked too (at time 0).

The 2D shapes with extrude and revolve, xor, the chamfer and fillet blends
and smooth_union of three shapes are drawn too.  Colours inside field
bodies and inner loops bounded by an outer counter
(which GLSL writes by unrolling the outer loop, docs/glsl.md) are in the
mix too: every program --check accepts must pass every step of
tests/t_corpus.sh.
"""
import math
import os
import random
import sys

INF = float("inf")
MAX_LINES = 60
MAX_COLS = 220      # a longer line is a deep expression, slow to audit and to read


def num(v):
    """A float literal: short, with a point (an int literal is an int)."""
    s = "%.3g" % v
    if "e" in s:
        s = "%.4f" % v
    if "." not in s:
        s += ".0"
    if s in ("-0.0",):
        s = "0.0"
    return s


class E:
    """A typed expression: text, type, value interval (floats), gradient
    bound in the point, compile-time flag; for distances, boundedness."""
    __slots__ = ("t", "ty", "lo", "hi", "L", "const", "bounded")

    def __init__(self, t, ty, lo=-INF, hi=INF, L=0.0, const=True, bounded=True):
        self.t, self.ty, self.lo, self.hi = t, ty, lo, hi
        self.L, self.const, self.bounded = L, const, bounded

    def amp(self):
        return max(abs(self.lo), abs(self.hi))


class Shape:
    """A shape expression: text, bounded, radius estimate about the origin,
    Lipschitz bound, whether it carries a colour."""
    __slots__ = ("t", "bounded", "R", "L", "coloured")

    def __init__(self, t, bounded=True, R=1.0, L=1.0, coloured=False):
        self.t, self.bounded, self.R, self.L, self.coloured = t, bounded, R, L, coloured


class Var:
    __slots__ = ("name", "e", "mutable")

    def __init__(self, name, e, mutable=False):
        self.name, self.e, self.mutable = name, e, mutable


class Scope:
    """Names in scope: typed values, shapes, the point, loop counters."""

    def __init__(self, parent=None, point=None, in_field=False):
        self.parent = parent
        self.vals = []          # Var
        self.shapes = []        # (name, Shape)
        self.point = point if point is not None else (parent.point if parent else None)
        self.in_field = in_field or (parent.in_field if parent else False)
        self.loop_depth = parent.loop_depth if parent else 0

    def all_vals(self):
        s, out = self, []
        while s:
            out.extend(s.vals)
            s = s.parent
        return out

    def all_shapes(self):
        s, out = self, []
        while s:
            out.extend(s.shapes)
            s = s.parent
        return out


class Gen:
    def __init__(self, seed, k):
        self.r = random.Random("sdfc-corpus/%d/%d" % (seed, k))
        # its own stream, so that the programs are those of the grammar
        # without time, some numbers moving
        self.rt = random.Random("sdfc-corpus-time/%d/%d" % (seed, k))
        self.n = 0
        self.noise = self.r.random() < 0.2
        # shapes built or applied inside field bodies (the idioms of IQ's
        # articles) in about two programs out of three; the others capture
        # every shape from outside the literal
        self.inner = self.r.random() < 0.65
        self.prefer_vars = 0.0      # more names, fewer literals (in shape functions)
        self.pfns = []      # (name, param ranges [(lo, hi)], result E template: lo, hi, L, is_dist)
        self.sfns = []      # (name, params [(kind, lo, hi)], R, L)
        self.lines = []
        self.used = set()

    # -- helpers -----------------------------------------------------------
    def name(self, base):
        self.n += 1
        return "%s%d" % (base, self.n)

    def chance(self, p):
        return self.r.random() < p

    def pick(self, seq):
        return self.r.choice(seq)

    def u(self, lo, hi):
        return self.r.uniform(lo, hi)

    # -- compile-time floats within [lo, hi] --------------------------------
    def cfloat(self, sc, lo, hi, depth=0):
        """A compile-time float expression whose value is in [lo, hi]."""
        cands = [v for v in sc.all_vals() if v.e.ty == "float" and v.e.const]
        ints = [v for v in sc.all_vals() if v.e.ty == "int" and v.e.const]
        roll = self.r.random() * (1.0 - self.prefer_vars)
        if depth < 2 and roll < 0.25 and cands:
            v = self.pick(cands)
            if v.e.lo >= lo and v.e.hi <= hi:
                return E(v.name, "float", v.e.lo, v.e.hi)
            if v.e.lo > 0 and v.e.hi > 0:
                c = self.u(0.2, 1.0) * min(hi / v.e.hi, 4.0)
                if v.e.lo * c >= lo and v.e.hi * c <= hi and c > 0.05:
                    return E("%s * %s" % (v.name, num(c)), "float", v.e.lo * c, v.e.hi * c)
        if depth < 2 and roll < 0.45 and ints:
            v = self.pick(ints)
            span = max(v.e.hi - v.e.lo, 1)
            step = self.u(0.2, 1.0) * (hi - lo) / span
            base = self.u(lo, hi - step * span) - step * v.e.lo
            e_lo, e_hi = base + step * v.e.lo, base + step * v.e.hi
            if lo <= e_lo and e_hi <= hi and step > 0.005:
                return E("%s + %s * float(%s)" % (num(base), num(step), v.name), "float",
                         min(e_lo, e_hi), max(e_lo, e_hi))
        if depth < 1 and roll < 0.5 and hi - lo > 0.1 and (cands or ints):
            a = self.cfloat(sc, lo, hi, depth + 1)
            b = self.cfloat(sc, lo, hi, depth + 1)
            f = self.pick(["min", "max", "mix"])
            if f == "mix":
                t = self.u(0.1, 0.9)
                return E("mix(%s, %s, %s)" % (a.t, b.t, num(t)), "float", min(a.lo, b.lo), max(a.hi, b.hi))
            return E("%s(%s, %s)" % (f, a.t, b.t), "float", min(a.lo, b.lo), max(a.hi, b.hi))
        if depth < 1 and roll < 0.53 and lo >= 0 and hi - lo > 0.2 and cands:
            a = self.cfloat(sc, lo + 0.05, hi - 0.05, depth + 1)
            return E("abs(%s)" % a.t if self.chance(0.5) else "clamp(%s, %s, %s)"
                     % (a.t, num(lo), num(hi)), "float", lo, hi)
        v = self.u(lo, hi)
        v = float(num(v))
        v = min(max(v, lo), hi)
        if hi - lo > 0.1 and self.rt.random() < 0.06:
            # a number that moves with time (docs/language.md "Time"): GLSL
            # writes it over sdfc_time; not constant, so no shape is chosen by it
            amp = self.rt.uniform(0.2, 0.45) * (hi - lo)
            m = min(max(v, lo + amp), hi - amp)
            w = self.rt.choice(["sin", "cos"])
            return E("(%s + %s * %s(%s * time))" % (num(m), num(amp), w, num(self.rt.uniform(0.5, 3.0))),
                     "float", m - amp, m + amp, const=False)
        if v == int(v) and abs(v) < 5 and self.chance(0.3):
            return E(str(int(v)), "float", v, v)      # an int literal where a float goes
        return E(num(v), "float", v, v)

    def cvec3(self, sc, lo, hi, positive=False):
        """A compile-time vec3 with components in [lo, hi]."""
        cands = [v for v in sc.all_vals() if v.e.ty == "vec3" and v.e.const
                 and v.e.lo >= lo and v.e.hi <= hi]
        roll = self.r.random()
        if cands and roll < 0.2:
            v = self.pick(cands)
            return E(v.name, "vec3", v.e.lo, v.e.hi)
        if roll < 0.35:
            a = self.cfloat(sc, lo, hi, depth=1)
            return E(self.pick(["vec3(%s)", "%s"]) % a.t if positive else "vec3(%s)" % a.t,
                     "vec3", a.lo, a.hi)
        comps = [self.cfloat(sc, lo, hi, depth=1) for _ in range(3)]
        if roll < 0.45 and lo <= 0 <= hi:
            comps[self.r.randrange(3)] = E("0", "float", 0, 0)
        return E("[%s]" % ", ".join(c.t for c in comps), "vec3",
                 min(c.lo for c in comps), max(c.hi for c in comps))

    def colour(self):
        return "[%s, %s, %s]" % tuple(num(self.u(0.05, 0.95)) for _ in range(3))

    # -- shapes --------------------------------------------------------------
    def primitive(self, sc, size=1.0):
        """A stdlib primitive (or a user shape function) with valid arguments."""
        s = size
        c = lambda lo, hi: self.cfloat(sc, lo * s, hi * s).t
        kinds = ["sphere", "box", "round_box", "box_frame", "torus", "capped_torus", "link",
                 "capsule", "cylinder", "cylinder3", "rounded_cylinder", "cone", "capped_cone",
                 "round_cone", "triangle", "cut_sphere", "octahedron", "pyramid", "hex_prism",
                 "tri_prism", "rhombus", "solid_angle", "ellipsoid", "sphere", "box",
                 "extrude", "revolve"]
        if self.sfns and sc.loop_depth == 0 and self.chance(0.3):
            return self.call_sfn(sc, s)
        k = self.pick(kinds)
        if k == "sphere":
            return Shape("sphere(%s)" % c(0.3, 1.0), R=s)
        if k == "box":
            return Shape("box(%s)" % self.cvec3(sc, 0.2 * s, 0.7 * s, True).t, R=1.25 * s)
        if k == "round_box":
            return Shape("round_box(%s, %s)" % (self.cvec3(sc, 0.3 * s, 0.7 * s, True).t, c(0.02, 0.2)), R=1.25 * s)
        if k == "box_frame":
            return Shape("box_frame(%s, %s)" % (self.cvec3(sc, 0.3 * s, 0.7 * s, True).t, c(0.03, 0.12)), R=1.25 * s)
        if k == "torus":
            return Shape("torus(%s, %s)" % (c(0.4, 0.8), c(0.08, 0.25)), R=1.05 * s)
        if k == "capped_torus":
            return Shape("capped_torus(%s, %s, %s)" % (c(0.4, 0.8), c(0.08, 0.2), num(self.u(20, 160))), R=s)
        if k == "link":
            return Shape("link(%s, %s, %s)" % (c(0.1, 0.4), c(0.2, 0.4), c(0.05, 0.15)), R=s)
        if k == "capsule":
            return Shape("capsule(%s, %s, %s)" % (self.cvec3(sc, -0.6 * s, -0.1 * s).t,
                                                 self.cvec3(sc, 0.1 * s, 0.6 * s).t, c(0.1, 0.3)), R=1.4 * s)
        if k == "cylinder":
            return Shape("cylinder(%s, %s)" % (c(0.2, 0.6), c(0.2, 0.7)), R=s)
        if k == "cylinder3":
            return Shape("cylinder(%s, %s, %s)" % (self.cvec3(sc, -0.6 * s, -0.2 * s).t,
                                                  self.cvec3(sc, 0.2 * s, 0.6 * s).t, c(0.1, 0.3)), R=1.4 * s)
        if k == "rounded_cylinder":
            return Shape("rounded_cylinder(%s, %s, %s)" % (c(0.3, 0.6), c(0.3, 0.6), c(0.02, 0.15)), R=s)
        if k == "cone":
            return Shape("cone(%s, %s)" % (c(0.3, 0.7), c(0.4, 1.0)), R=1.2 * s)
        if k == "capped_cone":
            return Shape("capped_cone(%s, %s, %s)" % (c(0.2, 0.6), c(0.05, 0.4), c(0.2, 0.6)), R=s)
        if k == "round_cone":
            h = self.u(0.5, 0.9) * s
            return Shape("round_cone(%s, %s, %s)" % (num(self.u(0.1, 0.3) * s), num(self.u(0.05, 0.2) * s),
                                                     num(h)), R=1.2 * s)
        if k == "triangle":
            return Shape("triangle(%s, %s, %s).round(%s)" % (
                self.cvec3(sc, -0.7 * s, 0.0).t, self.cvec3(sc, 0.0, 0.7 * s).t,
                "[%s, %s, %s]" % (num(0.6 * s), num(-0.5 * s), num(0.2 * s)), c(0.02, 0.1)), R=1.4 * s)
        if k == "cut_sphere":
            r = self.u(0.4, 0.9) * s
            return Shape("cut_sphere(%s, %s)" % (num(r), num(self.u(-0.8, 0.5) * r)), R=s)
        if k == "octahedron":
            return Shape("octahedron(%s)" % c(0.4, 1.0), R=s)
        if k == "pyramid":
            return Shape("pyramid(%s, %s)" % (c(0.3, 0.7), c(0.4, 1.0)), R=1.2 * s)
        if k == "hex_prism":
            return Shape("hex_prism(%s, %s)" % (c(0.2, 0.6), c(0.2, 0.6)), R=s)
        if k == "tri_prism":
            return Shape("tri_prism(%s, %s)" % (c(0.2, 0.5), c(0.2, 0.6)), R=1.2 * s)
        if k == "rhombus":
            return Shape("rhombus(%s, %s, %s)" % (c(0.3, 0.7), c(0.2, 0.6), c(0.1, 0.4)), R=s)
        if k == "extrude":           # a 2D shape of the xy-plane, made a prism
            sec = self.pick([
                "star(%d, %s, %s)" % (self.r.randint(3, 7), c(0.5, 0.8), c(0.15, 0.35)),
                "regular_polygon(%d, %s)" % (self.r.randint(3, 8), c(0.3, 0.7)),
                "rounded_rectangle([%s, %s], %s)" % (c(0.3, 0.6), c(0.2, 0.5), c(0.02, 0.15)),
                "arc(%s, %s, %s)" % (c(0.4, 0.7), num(self.u(30, 170)), c(0.04, 0.12)),
                "circle(%s)" % c(0.3, 0.7),
                "segment([%s, %s], [%s, %s]).round(%s)" % (c(-0.6, -0.2), c(-0.5, 0.0), c(0.2, 0.6),
                                                          c(0.0, 0.5), c(0.05, 0.15))])
            return Shape("extrude(%s, %s)" % (sec, c(0.1, 0.5)), R=1.2 * s)
        if k == "revolve":           # a section turned about the y axis
            sec = self.pick(["circle(%s)" % c(0.1, 0.25),
                             "rectangle([%s, %s])" % (c(0.05, 0.2), c(0.1, 0.4)),
                             "regular_polygon(%d, %s)" % (self.r.randint(3, 6), c(0.1, 0.25))])
            return Shape("revolve(%s, %s)" % (sec, c(0.35, 0.6)), R=1.2 * s)
        if k == "solid_angle":
            return Shape("solid_angle(%s, %s)" % (num(self.u(15, 80)), c(0.5, 1.0)), R=s)
        return Shape("ellipsoid(%s)" % self.cvec3(sc, 0.2 * s, 0.8 * s, True).t, R=s)

    def call_sfn(self, sc, s):
        name, params, R, L = self.pick(self.sfns)
        self.used.add(name)
        args = []
        for kind, lo, hi in params:
            if kind == "float":
                args.append(self.cfloat(sc, lo, hi).t)
            elif kind == "vec3":
                args.append(self.cvec3(sc, lo, hi).t)
            else:
                args.append(self.shape(sc, 0, size=0.5).t)
        return Shape("%s(%s)" % (name, ", ".join(args)), R=R, L=L)

    def shape(self, sc, depth, size=1.0, allow_colour=None, allow_unbounded=True):
        """A shape expression: a primitive, a name, a field literal, an
        operator or method applied to shapes."""
        if allow_colour is None:       # colours inside bodies now and then (docs/glsl.md)
            allow_colour = not sc.in_field or self.chance(0.25)
        roll = self.r.random()
        named = [x for x in sc.all_shapes() if allow_colour or not x[1].coloured]
        if named and roll < 0.2:
            n, sh = self.pick(named)
            return Shape(n, sh.bounded, sh.R, sh.L, sh.coloured)
        if sc.loop_depth > 0:
            depth = max(depth, 2)
        if depth >= 3 or roll < 0.45:
            if allow_unbounded and depth > 0 and self.chance(0.05):
                n = self.pick(["[0, 1, 0]", "[0, 1, 0.2]", "[0.3, 1, -0.2]", "[1, 1, 0]"])
                return Shape("plane(%s, %s)" % (n, num(self.u(0.3, 1.0))),
                             bounded=False, R=INF)
            if self.noise and not sc.in_field and depth > 0 and self.chance(0.08):
                return Shape("terrain(%s, %s, %d)" % (num(self.u(0.1, 0.3)), num(self.u(0.5, 1.5)),
                                                      self.r.randint(1, 3)), bounded=False, R=INF)
            return self.primitive(sc, size)
        if roll < 0.55 and depth < 2:
            return self.field_literal(sc, depth + 1, size)
        if roll < 0.75:
            op = self.pick(["|", "|", "&", "-", "union", "intersect", "subtract", "smooth_union",
                            "smooth_union", "smooth_intersect", "smooth_subtract", "morph", "union3", "&comp",
                            "xor", "chamfer_union", "round_union", "chamfer_intersect", "round_intersect",
                            "smooth_union3"])
            a = self.shape(sc, depth + 1, size, allow_colour, allow_unbounded)
            # an intersection keeps something when its second operand is the larger
            big = op in ("&", "intersect", "smooth_intersect", "chamfer_intersect", "round_intersect")
            b = self.shape(sc, depth + 1, size * (self.u(1.1, 1.6) if big else self.u(0.5, 1.0)),
                           allow_colour, allow_unbounded)
            L = max(a.L, b.L)
            col = a.coloured or b.coloured
            if op in ("chamfer_union", "round_union", "chamfer_intersect", "round_intersect"):
                L = 1.41421356 * L           # their declared bound (docs/language.md)
            if op in ("|", "union", "smooth_union", "morph", "xor", "chamfer_union", "round_union",
                      "smooth_union3"):
                bounded, R = a.bounded and b.bounded, max(a.R, b.R)
            elif op in ("&", "intersect", "smooth_intersect", "chamfer_intersect", "round_intersect"):
                bounded, R = a.bounded or b.bounded, min(a.R, b.R)
            else:
                bounded, R = a.bounded, a.R
            if op in ("|", "&", "-"):
                return Shape("(%s %s %s)" % (a.t, op, b.t), bounded, R, L, col)
            if op in ("union", "intersect", "subtract", "xor"):
                return Shape("%s(%s, %s)" % (op, a.t, b.t), bounded, R, L, col)
            if op == "smooth_union3":
                c = self.primitive(sc, size * 0.6)
                c = self.method(sc, c, translate=True)
                return Shape("smooth_union(%s, %s, %s, %s)" % (a.t, b.t, c.t, self.cfloat(sc, 0.0, 0.3).t),
                             bounded and c.bounded, max(R, c.R), max(L, c.L), col)
            if op == "union3":
                c = self.primitive(sc, size * 0.6)
                c = self.method(sc, c, translate=True)
                return Shape("union(%s, %s, %s)" % (a.t, b.t, c.t), bounded and c.bounded,
                             max(R, c.R), max(L, c.L), col)
            if op == "&comp":
                return Shape("(%s & complement(%s))" % (a.t, b.t), a.bounded, a.R, L, col)
            if op == "morph":
                return Shape("morph(%s, %s, %s)" % (a.t, b.t, num(self.u(0.1, 0.9))), bounded, R, L, col)
            return Shape("%s(%s, %s, %s)" % (op, a.t, b.t, self.cfloat(sc, 0.0, 0.4).t), bounded, R, L, col)
        a = self.shape(sc, depth + 1, size, allow_colour, allow_unbounded)
        for _ in range(self.r.randint(1, 2)):
            a = self.method(sc, a, allow_colour=allow_colour)
        return a

    def method(self, sc, a, translate=False, allow_colour=False):
        """One method on a shape (x.f(args) or f(x, args))."""
        ms = ["translate", "translate", "rotate", "rotate_x", "rotate_y", "rotate_z", "scale",
              "stretch", "round", "onion", "elongate", "mirror", "repeat_n", "repeat_polar",
              "twist", "bend", "displace", "lipschitz"]
        if self.noise:
            ms += ["noisy", "rough"]
        if allow_colour:
            ms += ["color", "color", "material"]
        if a.bounded and a.R < 1.0:
            ms.append("repeat")
        m = "translate" if translate else self.pick(ms)
        if m in ("repeat_n", "repeat_polar", "twist", "bend") and not (a.bounded and a.R < 3.0):
            m = "translate"     # a copy per cell or sector, a bounded slope: only for compact shapes
        call = (lambda f, *args: "%s.%s(%s)" % (a.t, f, ", ".join(args))) if self.chance(0.75) else \
               (lambda f, *args: "%s(%s)" % (f, ", ".join((a.t,) + args)))
        B, R, L, col = a.bounded, a.R, a.L, a.coloured
        if m == "translate":
            v = self.cvec3(sc, -0.8, 0.8)
            return Shape(call("translate", v.t), B, R + v.amp() * 1.74, L, col)
        if m == "rotate":
            return Shape(call("rotate", self.cvec3(sc, 0.2, 1.0).t, num(self.u(-180, 180))), B, R, L, col)
        if m in ("rotate_x", "rotate_y", "rotate_z"):
            return Shape(call(m, self.cfloat(sc, -90, 90).t), B, R, L, col)
        if m == "scale":
            f = self.cfloat(sc, 0.5, 1.5)
            return Shape(call("scale", f.t), B, R * f.hi, L, col)
        if m == "stretch":
            v = self.cvec3(sc, 0.6, 1.4, True)
            return Shape(call("stretch", v.t), B, R * v.hi, L, col)
        if m == "round":
            f = self.cfloat(sc, 0.0, 0.15)
            return Shape(call("round", f.t), B, R + f.hi, L, col)
        if m == "onion":
            f = self.cfloat(sc, 0.02, 0.1)
            return Shape(call("onion", f.t), B, R + f.hi, L, col)
        if m == "elongate":
            v = self.cvec3(sc, 0.0, 0.4, True)
            return Shape(call("elongate", v.t), B, R + v.hi * 1.74, L, col)
        if m == "mirror":
            return Shape(call("mirror", self.pick(["[1, 0, 0]", "[0, 1, 0]", "[1, 0, 1]", "[1, 1, 1]"])),
                         B, R, L, col)
        if m == "repeat_n":
            per = self.u(2.2, 3.0) * max(a.R, 0.3)
            n = self.r.randint(0, 2)
            v = "[%s, 0, 0]" % num(per) if self.chance(0.5) else "[%s, 0, %s]" % (num(per), num(per))
            return Shape(call("repeat", v, "[%d, 0, %d]" % (n, n) if self.chance(0.5) else "vec3(%d)" % n),
                         B, R + per * n * 1.42, L, col)
        if m == "repeat":
            per = num(self.u(2.2, 3.0) * max(a.R, 0.3))
            return Shape(call("repeat", self.pick(["[%s, 0, 0]" % per, "vec3(%s)" % per])), False, INF, L, col)
        if m == "repeat_polar":
            # the copy must fit in its sector: moved out to d > R / sin(pi / n)
            n = self.r.randint(2, 6)
            dd = 1.15 * min(R, 1.5) / math.sin(math.pi / n)
            a = Shape("%s.translate([%s, 0, 0])" % (a.t, num(dd)), B, R + dd, L, col)
            call = (lambda f, *args: "%s.%s(%s)" % (a.t, f, ", ".join(args)))
            return Shape(call("repeat_polar", self.pick([str(n), num(n)])), B, a.R, L, col)
        if m == "twist":
            k = self.u(-1.5, 1.5)
            rho = min(R, 3.0)
            return Shape(call("twist", num(k)), B, R, L * 0.5 * (abs(k) * rho + math.sqrt(k * k * rho * rho + 4)), col)
        if m == "bend":
            k = self.u(-0.6, 0.6)
            return Shape(call("bend", num(k)), B, R, L * (1 + abs(k) * min(R, 3.0)), col)
        if m == "displace":
            amp, freq = self.u(0.01, 0.06), self.u(3, 10)
            return Shape(call("displace", num(amp), num(freq)), B, R + amp, L + amp * freq * 1.74, col)
        if m == "noisy":
            amp = self.u(0.02, 0.1)
            return Shape(call("noisy", num(amp), num(self.u(1, 4))), B, R + amp, max(L, 1.0), col)
        if m == "rough":
            amp = self.u(0.02, 0.08)
            return Shape(call("rough", num(amp), num(self.u(1, 4)), str(self.r.randint(1, 3))), B, R + amp,
                         max(L, 1.0), col)
        if m == "lipschitz":
            return Shape(call("lipschitz", num(math.ceil(L * 12) / 10)), B, R, math.ceil(L * 12) / 10, col)
        if m == "color":
            return Shape(call("color", self.colour()), B, R, L, True)
        return Shape(call("material", "{ color: %s; specular: %s; shininess: %d; }" % (
            self.colour(), num(self.u(0, 1)), self.r.randint(4, 64))), B, R, L, True)

    # -- points, perturbations, distances, conditions -----------------------
    def point(self, sc, q=None, inline=True):
        """A vec3 point expression derived from the point, and its L; the
        long forms (a rotation, a wobble) only for a `let` of their own."""
        aliases = [v for v in sc.all_vals() if v.e.ty == "point"]
        base_L = 1.0
        p = q or sc.point
        if q is None and aliases and self.chance(0.5):
            v = self.pick(aliases)
            p, base_L = v.name, v.e.L
        t, L, b = self.point_form(sc, p, inline)
        return t, L * base_L, b

    def point_form(self, sc, p, inline):
        roll = self.r.random()
        if roll < 0.35:
            return p, 1.0, True
        if roll < 0.6:
            v = self.cvec3(sc, -0.8, 0.8)
            return "(%s - %s)" % (p, v.t), 1.0, True
        if roll < 0.68:
            return "%s.%s" % (p, self.pick(["zyx", "yzx", "xzy", "zxy"])), 1.0, True
        if roll < 0.8 and self.chance(0.3):
            c = self.u(1.5, 2.5)
            return "(mod(%s + %s, %s) - %s)" % (p, num(c / 2), num(c), num(c / 2)), 1.0, False
        if roll < 0.76:
            return self.pick(["abs(%s)" % p, "[abs(%s.x), %s.y, %s.z]" % (p, p, p),
                              "[%s.x, abs(%s.y), %s.z]" % (p, p, p)]), 1.0, True
        if inline or roll < 0.76:
            return "%s.%s" % (p, self.pick(["zyx", "yzx", "xzy", "zxy", "xyz"])), 1.0, True
        if roll < 0.84:
            a = self.u(0, 2 * math.pi)
            # a rotation about y with literal cos and sin: rounding keeps L a hair above 1
            return "[%s * %s.x - %s * %s.z, %s.y, %s * %s.x + %s * %s.z]" % (
                num(math.cos(a)), p, num(math.sin(a)), p, p, num(math.sin(a)), p, num(math.cos(a)), p), 1.01, True
        # a bounded wobble: p + a sin(k p.y) e_x, L <= 1 + a k
        a, k = self.u(0.03, 0.12), self.u(2, 5)
        return "(%s + [%s * sin(%s * %s.y), 0, 0])" % (p, num(a), num(k), p), 1 + a * k, True

    def pert(self, sc, depth=0):
        """A small point-dependent float (range and L known): a ripple."""
        p = sc.point
        roll = self.r.random()
        pv = [v for v in sc.all_vals() if v.e.ty == "float" and not v.e.const and v.e.amp() < 3]
        fs = [f for f in self.pfns if not f[3]]
        if fs and roll < 0.25:
            return self.call_pfn(sc, self.pick(fs))
        if pv and roll < 0.35:
            v = self.pick(pv)
            return E(v.name, "float", v.e.lo, v.e.hi, v.e.L, False)
        if roll < 0.55:
            f, k = self.pick(["sin", "cos"]), self.u(1, 6)
            ax = self.pick(["x", "y", "z"])
            ph = self.u(0, 3)
            return E("%s(%s * %s.%s + %s)" % (f, num(k), p, ax, num(ph)), "float", -1, 1, k, False)
        if roll < 0.62 and self.noise:
            k = self.u(0.5, 2.5)
            if self.chance(0.5):
                return E("noise3(%s * %s)" % (p, num(k)), "float", -1, 1, 5.2 * k, False)
            o = self.r.randint(1, 3)
            return E("fbm3(%s * %s, %d)" % (p, num(k), o), "float", -2, 2, 5.2 * k * o, False)
        if roll < 0.7:
            e0 = self.u(-1, 0.5)
            w = self.u(0.5, 2)
            return E("smoothstep(%s, %s, %s.%s)" % (num(e0), num(e0 + w), p, self.pick("xyz")), "float",
                     0, 1, 1.5 / w, False)
        if roll < 0.76:
            k = self.u(1, 4)
            return E("sin(%s * length(%s.xz))" % (num(k), p), "float", -1, 1, k, False)
        if roll < 0.82:
            k = self.u(1, 4)
            return E("sin(%s * dot(%s, %s))" % (num(k), p, "normalize([1, 2, 3])"), "float", -1, 1, k, False)
        if depth < 2 and roll < 0.9:
            a, b = self.pert(sc, depth + 1), self.pert(sc, depth + 1)
            op = self.pick(["*", "+", "min", "max", "mix"])
            if op == "*":
                return E("%s * %s" % (a.t, b.t), "float", -a.amp() * b.amp(), a.amp() * b.amp(),
                         a.L * b.amp() + b.L * a.amp(), False)
            if op == "+":
                return E("(%s + %s)" % (a.t, b.t), "float", a.lo + b.lo, a.hi + b.hi, a.L + b.L, False)
            if op == "mix":
                return E("mix(%s, %s, %s)" % (a.t, b.t, num(self.u(0.2, 0.8))), "float", min(a.lo, b.lo),
                         max(a.hi, b.hi), max(a.L, b.L), False)
            return E("%s(%s, %s)" % (op, a.t, b.t), "float", min(a.lo, b.lo), max(a.hi, b.hi), max(a.L, b.L), False)
        if depth < 2:
            a = self.pert(sc, depth + 1)
            f = self.pick(["abs", "clamp", "tern", "sq"])
            if f == "abs":
                return E("abs(%s)" % a.t, "float", 0, a.amp(), a.L, False)
            if f == "clamp":
                return E("clamp(%s, -0.5, 0.5)" % a.t, "float", max(a.lo, -0.5), min(a.hi, 0.5), a.L, False)
            if f == "sq":
                return E("sqrt(abs(%s) + 1.0)" % a.t, "float", 1, math.sqrt(a.amp() + 1), a.L / 2, False)
            b = self.pert(sc, depth + 1)
            c = self.cond(sc)
            return E("(%s ? %s : %s)" % (c, a.t, b.t), "float", min(a.lo, b.lo), max(a.hi, b.hi),
                     max(a.L, b.L), False)
        return E("sin(%s.x)" % p, "float", -1, 1, 1, False)

    def call_pfn(self, sc, f, q=None, Lq=1.0):
        name, params, res, is_dist = f
        self.used.add(name)
        args = [q or self.point(sc)[0]]
        for lo, hi in params:
            args.append(self.cfloat(sc, lo, hi).t)
        return E("%s(%s)" % (name, ", ".join(args)), "float", res.lo, res.hi, res.L * Lq, False, res.bounded)

    def cond(self, sc):
        """A bool: comparisons of the point, of locals, combined."""
        p = sc.point
        roll = self.r.random()
        bv = [v for v in sc.all_vals() if v.e.ty == "bool"]
        iv = [v for v in sc.all_vals() if v.e.ty == "int"]
        if bv and roll < 0.2:
            return self.pick(bv).name
        if iv and roll < 0.35:
            v = self.pick(iv)
            return "%s %s %d" % (v.name, self.pick(["==", "!=", "<", ">=", "<="]),
                                 self.r.randint(int(v.e.lo), int(v.e.hi)))
        if roll < 0.7 and p:
            return "%s.%s %s %s" % (p, self.pick("xyz"), self.pick(["<", ">", "<=", ">="]), num(self.u(-0.8, 0.8)))
        if roll < 0.8 and p:
            return "length(%s) %s %s" % (p, self.pick(["<", ">"]), num(self.u(0.3, 1.5)))
        if roll < 0.9 and p:
            a, b = self.pick(["x", "y", "z"]), self.pick(["x", "y", "z"])
            return "%s.%s * %s.%s > %s" % (p, a, p, b, num(self.u(-0.2, 0.2)))
        a = self.cond_simple(sc)
        return self.pick(["!(%s)" % a, "(%s) && (%s)" % (a, self.cond_simple(sc)),
                          "(%s) || (%s)" % (a, self.cond_simple(sc))])

    def cond_simple(self, sc):
        p = sc.point
        if p:
            return "%s.%s %s %s" % (p, self.pick("xyz"), self.pick(["<", ">"]), num(self.u(-0.8, 0.8)))
        return self.pick(["true", "false"])

    def dist(self, sc, depth, allow_unbounded=True):
        """A distance (float) in a point context: an applied shape, a
        formula, a combination; its L and boundedness tracked."""
        p = sc.point
        roll = self.r.random()
        dv = [v for v in sc.all_vals() if v.e.ty == "dist"]
        dfs = [f for f in self.pfns if f[3]]
        if depth >= 3 or roll < 0.6:
            r2 = self.r.random()
            if dfs and r2 < 0.15:
                q, Lq, qb = self.point(sc)
                e = self.call_pfn(sc, self.pick(dfs), q, Lq)
                e.bounded = e.bounded and qb
                return e
            if dv and r2 < 0.25:
                v = self.pick(dv)
                return E(v.name, "float", L=v.e.L, const=False, bounded=v.e.bounded)
            named = [x for x in sc.all_shapes() if not x[1].coloured]
            if r2 < 0.7 and (self.inner or named):
                # a shape applied to a point: built here, or a name in scope
                q, Lq, qb = self.point(sc)
                if self.inner:
                    sh = self.shape(sc, 2 if self.chance(0.6) else 1, size=self.u(0.4, 1.0),
                                    allow_colour=False, allow_unbounded=allow_unbounded)
                else:
                    n, sh = self.pick(named)
                    sh = Shape(n, sh.bounded, sh.R, sh.L)
                t = apply(sh.t, q)
                return E(t, "float", L=sh.L * Lq, const=False, bounded=sh.bounded and qb)
            q, Lq, qb = self.point(sc)
            f = self.r.randrange(7)
            if f == 0:
                return E("length(%s) - %s" % (q, self.cfloat(sc, 0.2, 0.9).t), "float", L=Lq, const=False, bounded=qb)
            if f == 1:
                return E("box_distance(%s, %s)" % (q, self.cvec3(sc, 0.15, 0.7, True).t), "float", L=Lq,
                         const=False, bounded=qb)
            if f == 2:
                return E("segment_distance(%s, %s, %s) - %s" % (q, self.cvec3(sc, -0.6, 0.0).t,
                                                                self.cvec3(sc, 0.0, 0.6).t, self.cfloat(sc, 0.05, 0.3).t),
                         "float", L=Lq, const=False, bounded=qb)
            if f == 3:
                return E("length([length(%s.xz) - %s, %s.y]) - %s" % (q, self.cfloat(sc, 0.4, 0.8).t, q,
                                                                      self.cfloat(sc, 0.05, 0.25).t),
                         "float", L=Lq, const=False, bounded=qb)
            if f == 4:
                return E("extrude_distance(box_distance_2d(%s.xz, %s), %s.y, %s)" % (
                    q, "[%s, %s]" % (self.cfloat(sc, 0.2, 0.6).t, self.cfloat(sc, 0.2, 0.6).t), q,
                    self.cfloat(sc, 0.1, 0.5).t), "float", L=Lq, const=False, bounded=qb)
            if f == 5 and allow_unbounded:
                return E("%s.y + %s" % (p, num(self.u(0.3, 1.0))), "float", L=1, const=False, bounded=False)
            return E("max(length(%s.xz) - %s, abs(%s.y) - %s)" % (q, self.cfloat(sc, 0.2, 0.6).t, q,
                                                                  self.cfloat(sc, 0.2, 0.7).t),
                     "float", L=Lq, const=False, bounded=qb)
        a = self.dist(sc, depth + 1, allow_unbounded)
        if roll < 0.8:
            b = self.dist(sc, depth + 1, allow_unbounded)
            op = self.pick(["min", "max", "sub", "smin", "smax", "mix", "min", "smin", "min", "smin"])
            L = max(a.L, b.L)
            if op == "min":
                return E("min(%s, %s)" % (a.t, b.t), "float", L=L, const=False, bounded=a.bounded and b.bounded)
            if op == "max":
                return E("max(%s, %s)" % (a.t, b.t), "float", L=L, const=False, bounded=a.bounded or b.bounded)
            if op == "sub":
                return E("max(%s, -(%s))" % (a.t, b.t), "float", L=L, const=False, bounded=a.bounded)
            if op == "mix":
                return E("mix(%s, %s, %s)" % (a.t, b.t, num(self.u(0.2, 0.8))), "float", L=L, const=False,
                         bounded=a.bounded and b.bounded)
            k = self.cfloat(sc, 0.05, 0.4).t
            return E("%s(%s, %s, %s)" % (op, a.t, b.t, k), "float", L=L, const=False,
                     bounded=(a.bounded and b.bounded) if op == "smin" else (a.bounded or b.bounded))
        if roll < 0.88:
            amp = self.u(0.01, 0.12)
            e = self.pert(sc)
            amp = min(amp, 0.2 / max(e.amp(), 1e-3))
            return E("%s + %s * %s" % (a.t, num(amp), e.t), "float", L=a.L + float(num(amp)) * e.L * 1.01,
                     const=False, bounded=a.bounded)
        if roll < 0.94:
            return E("(%s) - %s" % (a.t, self.cfloat(sc, 0.0, 0.1).t), "float", L=a.L, const=False,
                     bounded=a.bounded)
        return E("abs(%s) - %s" % (a.t, self.cfloat(sc, 0.02, 0.1).t), "float", L=a.L, const=False,
                 bounded=a.bounded)

    # -- bodies --------------------------------------------------------------
    def field_body(self, sc, ind, depth):
        """Statements of an `sdf(p) { }` body; returns (lines, distance E)."""
        lines = []
        pad = "    " * ind
        n_stmts = self.r.randint(0, 4) if depth <= 2 else 0
        d = None        # the var holding the running distance, if any
        dE = None
        for _ in range(n_stmts):
            roll = self.r.random()
            if roll < 0.12:
                q, Lq, qb = self.point(sc, inline=False)
                if qb:
                    n = self.name("q")
                    lines.append("%slet %s = %s;" % (pad, n, q))
                    sc.vals.append(Var(n, E(n, "point", L=Lq, const=False)))
            elif roll < 0.3 and self.inner:
                n = self.name("s")
                sh = self.shape(sc, 1, size=self.u(0.5, 1.0), allow_colour=False)
                lines.append("%slet %s = %s;" % (pad, n, sh.t))
                sc.shapes.append((n, sh))
            elif roll < 0.38:
                n = self.name("k")
                e = self.cfloat(sc, 0.1, 0.9)
                lines.append("%slet %s = %s;" % (pad, n, e.t))
                sc.vals.append(Var(n, e))
            elif roll < 0.45:
                n = self.name("w")
                e = self.pert(sc)
                lines.append("%slet %s = %s;" % (pad, n, e.t))
                sc.vals.append(Var(n, e))
            elif roll < 0.5:
                n = self.name("b")
                lines.append("%slet %s = %s;" % (pad, n, self.cond(sc)))
                sc.vals.append(Var(n, E(n, "bool", const=False)))
            elif d is None:
                d = self.name("d")
                dE = self.dist(sc, 1)
                lines.append("%svar %s = %s;" % (pad, d, dE.t))
            elif roll < 0.7 and self.loop_ok(sc):
                lines += self.loop(sc, ind, d, dE)
            elif roll < 0.85:
                c = self.cond(sc)
                e1 = self.combine(sc, d, dE)
                e2 = self.combine(sc, d, dE)
                line = "%sif %s { %s = %s; }%s" % (pad, c, d, e1.t,
                                                  (" else { %s = %s; }" % (d, e2.t)) if self.chance(0.6) else "")
                if len(line) > 100:
                    line = line.replace("{ ", "{\n%s    " % pad).replace("; }", ";\n%s}" % pad)
                lines.append(line)
                dE = E(d, "float", L=max(e1.L, e2.L), const=False, bounded=e1.bounded and e2.bounded)
            else:
                e = self.combine(sc, d, dE)
                lines.append("%s%s = %s;" % (pad, d, e.t))
                dE = E(d, "float", L=e.L, const=False, bounded=e.bounded)
            if d is not None and dE is not None:
                # later expressions may read the running distance
                sc.vals = [v for v in sc.vals if v.name != d]
                sc.vals.append(Var(d, E(d, "dist", L=dE.L, const=False, bounded=dE.bounded), True))
        if d is not None and self.chance(0.8):
            if self.chance(0.2):
                c = self.cond(sc)
                e2 = self.dist(sc, 2)
                lines.append("%sreturn %s ? %s : %s;" % (pad, c, d, e2.t))
                return lines, E("", "float", L=max(dE.L, e2.L), const=False, bounded=dE.bounded and e2.bounded)
            lines.append("%sreturn %s;" % (pad, d))
            return lines, dE
        e = self.dist(sc, 1)
        lines.append("%sreturn %s;" % (pad, e.t))
        return lines, e

    def loop_ok(self, sc):
        return sc.loop_depth < 1

    def combine(self, sc, d, dE):
        """d combined with a new distance: min, smin, max, a ripple."""
        e = self.dist(sc, 2)
        op = self.pick(["min", "min", "smin", "smin", "max", "sub", "smax"])
        if op == "min":
            return E("min(%s, %s)" % (d, e.t), "float", L=max(dE.L, e.L), const=False,
                     bounded=dE.bounded and e.bounded)
        if op == "smin":
            return E("smin(%s, %s, %s)" % (d, e.t, self.cfloat(sc, 0.05, 0.4).t), "float", L=max(dE.L, e.L),
                     const=False, bounded=dE.bounded and e.bounded)
        if op == "sub":
            return E("max(%s, -(%s))" % (d, e.t), "float", L=max(dE.L, e.L), const=False, bounded=dE.bounded)
        if op == "smax":
            return E("smax(%s, %s, %s)" % (d, e.t, self.cfloat(sc, 0.05, 0.3).t), "float", L=max(dE.L, e.L),
                     const=False, bounded=dE.bounded or e.bounded)
        return E("max(%s, %s)" % (d, e.t), "float", L=max(dE.L, e.L), const=False,
                 bounded=dE.bounded or e.bounded)

    def loop(self, sc, ind, d, dE):
        """`for i in a..b { ... }`: shapes sized and placed by the counter,
        their min taken; now and then a `continue` or a `break` on the point."""
        pad = "    " * ind
        i = self.name("i")
        a = self.r.randint(0, 2)
        b = a + self.r.randint(1, 6 - a) if a < 6 else 6
        b = min(b, 6)
        inner = Scope(sc)
        inner.loop_depth = sc.loop_depth + 1
        inner.vals.append(Var(i, E(i, "int", a, b - 1)))
        bound = str(b)
        nlets = [v for v in sc.all_vals() if v.e.ty == "int" and v.e.const and v.e.lo == v.e.hi
                 and a < v.e.lo <= 6 and not v.name.startswith("i")]
        if nlets and self.chance(0.5):
            v = self.pick(nlets)      # a top-level `let N = 4;` as the bound
            b, bound = int(v.e.lo), v.name
            inner.vals[-1] = Var(i, E(i, "int", a, b - 1))
        lines = ["%sfor %s in %d..%s {" % (pad, i, a, bound)]
        body_pad = pad + "    "
        span = b - a
        if self.chance(0.2):
            lines.append("%sif %s { continue; }" % (body_pad, self.pick(["%s == %d" % (i, self.r.randint(a, b - 1)),
                                                                      self.cond(inner)])))
        if self.inner and self.chance(0.3):
            n = self.name("s")
            sh = self.primitive(inner, size=self.u(0.3, 0.6))
            lines.append("%slet %s = %s;" % (body_pad, n, sh.t))
            inner.shapes.append((n, sh))
        roll = self.r.random()
        named = [x for x in inner.shapes + sc.all_shapes() if not x[1].coloured]
        if roll < 0.5 and (self.inner or named):
            # the idiom: min of shapes placed along an axis by the counter
            step = self.u(0.3, 0.7)
            off = -step * (a + b - 1) / 2
            ax = self.pick([0, 1, 2])
            comp = ["0", "0", "0"]
            comp[ax] = "%s + %s * float(%s)" % (num(off), num(step), i)
            if self.inner:
                sh = self.primitive(inner, size=self.u(0.2, 0.4))
                if self.chance(0.3):
                    sh = self.method(inner, sh)
            else:
                n, sh = self.pick(named)
                sh = Shape(n, sh.bounded, sh.R, sh.L)
            op = self.pick(["min", "min", "smin"])
            tail = (", %s" % self.cfloat(inner, 0.05, 0.3).t) if op == "smin" else ""
            app = apply(sh.t, "%s - [%s]" % (sc.point, ", ".join(comp)))
            lines.append("%s%s = %s(%s, %s%s);" % (body_pad, d, op, d, app, tail))
            L = max(dE.L, sh.L)
            bounded = dE.bounded and sh.bounded
        else:
            e = self.combine(inner, d, dE)
            lines.append("%s%s = %s;" % (body_pad, d, e.t))
            L, bounded = e.L, e.bounded
        if self.chance(0.25):
            # a loop bounded by the counter: GLSL unrolls the outer one
            j = self.name("j")
            r0 = self.u(0.08, 0.15)
            comp = ["0", "0", "0"]
            comp[self.pick([0, 1, 2])] = "%s * float(%s) - %s * float(%s)" % (
                num(self.u(0.2, 0.4)), i, num(self.u(0.1, 0.2)), j)
            lines.append("%sfor %s in 0..%s { %s = min(%s, %s); }" % (
                body_pad, j, i, d, d,
                apply("sphere(%s + 0.01 * float(%s))" % (num(r0), j),
                      "%s - [%s]" % (sc.point, ", ".join(comp)))))
        if self.chance(0.15):
            lines.append("%sif %s { break; }" % (body_pad, self.cond(inner)))
        lines.append("%s}" % pad)
        dE.L, dE.bounded = max(dE.L, L), dE.bounded and bounded
        del span
        return lines

    def field_literal(self, sc, depth, size=1.0):
        """`sdf(p) { ... }` with its bound declared from the tracked L."""
        pname = self.pick(["p", "p", "p", "q", "pos"])
        # the literal sees the compile-time names around it, never the
        # point-dependent locals of an enclosing body
        inner = Scope(None, point=pname, in_field=True)
        inner.vals = [v for v in sc.all_vals() if v.e.const]
        inner.shapes = sc.all_shapes()
        ind = 1 if depth <= 1 else 2
        body, e = self.field_body(inner, ind, depth)
        if len(body) == 1 and self.chance(0.7):
            head = "sdf(%s) { %s }" % (pname, body[0].strip())
        else:
            head = "sdf(%s) {\n%s\n%s}" % (pname, "\n".join(body), "    " * (ind - 1))
        L = e.L
        if L > 1.0001:
            Ld = math.ceil(L * 1.1 * 100) / 100
            head += ".lipschitz(%s)" % num(Ld)
            L = Ld
        elif self.chance(0.5):
            head += ".bound()"
        return Shape(head, e.bounded, 3.0 if e.bounded else INF, L)

    # -- items ---------------------------------------------------------------
    def top_lets(self, sc):
        for _ in range(self.r.randint(0, 3)):
            roll = self.r.random()
            if roll < 0.4:
                n = self.pick(["r", "size", "k", "rad", "h", "t"]) + str(self.n + 1)
                self.n += 1
                e = self.cfloat(sc, 0.3, 0.8)
                ann = ": float" if self.chance(0.2) else ""
                self.lines.append("let %s%s = %s;" % (n, ann, e.t))
                sc.vals.append(Var(n, e))
            elif roll < 0.65:
                n = self.name("c")
                e = self.cvec3(sc, -0.5, 0.5)
                self.lines.append("let %s = %s;" % (n, e.t))
                sc.vals.append(Var(n, e))
            elif roll < 0.8:
                n = self.name("N")
                v = self.r.randint(2, 5)
                self.lines.append("let %s = %d;" % (n, v))
                sc.vals.append(Var(n, E(n, "int", v, v)))
            else:
                n = self.name("tint")
                self.lines.append("let %s = %s;" % (n, self.colour()))

    def point_fn(self, sc):
        """fn NAME(p: vec3, k: float) -> float: a ripple (a sum over a loop,
        with a var and maybe a break) or a distance."""
        name = self.name(self.pick(["wave", "bump", "ripple", "dist", "field", "blob"]))
        pname = self.pick(["p", "x", "pt"])
        fsc = Scope(sc, point=pname, in_field=True)
        params = []
        plist = ["%s: vec3" % pname]
        if self.chance(0.7):
            kn = self.pick(["k", "freq", "amp", "r"])
            lo, hi = (0.5, 3.0) if kn != "r" else (0.2, 0.6)
            fsc.vals.append(Var(kn, E(kn, "float", lo, hi)))
            params.append((lo, hi))
            plist.append("%s: float" % kn)
        ret = " -> float" if self.chance(0.8) else ""
        out = ["fn %s(%s)%s {" % (name, ", ".join(plist), ret)]
        is_dist = self.chance(0.5)
        if is_dist:
            body, e = self.field_body(fsc, 1, 2)
            out += body
            res = E("", "float", L=e.L, const=False, bounded=e.bounded)
        else:
            acc = self.name("acc")
            out.append("    var %s = 0.0;" % acc)
            a = self.r.randint(0, 1)
            b = a + self.r.randint(1, 5)
            i = self.name("i")
            fsc.vals.append(Var(i, E(i, "int", a, b - 1, 0, True)))
            inner_p = self.pert(fsc)
            w = 1.0 / (b - a)
            out.append("    for %s in %d..%d {" % (i, a, b))
            out.append("        %s += %s * %s / float(%s + 1);" % (acc, num(w), inner_p.t, i))
            if self.chance(0.3):
                out.append("        if %s > %s { break; }" % (acc, num(self.u(0.3, 0.9))))
            out.append("    }")
            A = inner_p.amp() * w * sum(1.0 / (j + 1) for j in range(a, b))
            Lr = inner_p.L * w * sum(1.0 / (j + 1) for j in range(a, b))
            if self.chance(0.4):
                out.append("    return clamp(%s, -1.0, 1.0);" % acc)
                A = min(A, 1.0)
            else:
                out.append("    return %s;" % acc)
            res = E("", "float", -A, A, Lr, False)
        out.append("}")
        self.lines += out
        self.pfns.append((name, params, res, is_dist))

    def shape_fn(self, sc):
        """fn NAME(params) -> shape: built from its parameters (radius,
        centre, a shape), now and then as a field literal capturing them."""
        name = self.name(self.pick(["ball", "pillar", "gem", "part", "ring", "knob", "wrap"]))
        fsc = Scope(sc)
        params, plist = [], []
        for _ in range(self.r.randint(1, 2)):
            kind = self.pick(["float", "float", "vec3", "shape"])
            pn = self.name(self.pick(["r", "c", "s"]) if kind != "shape" else "s")
            if kind == "float":
                lo, hi = 0.2, 0.6
                fsc.vals.append(Var(pn, E(pn, "float", lo, hi)))
            elif kind == "vec3":
                lo, hi = -0.5, 0.5
                fsc.vals.append(Var(pn, E(pn, "vec3", lo, hi)))
            else:
                lo = hi = 0
                fsc.shapes.append((pn, Shape(pn, True, 1.0, 1.0)))
            params.append((kind, lo, hi))
            plist.append("%s: %s" % (pn, kind))
        out = ["fn %s(%s) -> shape {" % (name, ", ".join(plist))]
        if self.chance(0.3):
            ln = self.name("b")
            sh = self.primitive(fsc, 0.6)
            out.append("    let %s = %s;" % (ln, sh.t))
            fsc.shapes.append((ln, sh))
        self.prefer_vars = 0.6
        sh = self.shape(fsc, 1, size=0.6, allow_colour=False)
        self.prefer_vars = 0.0
        if not sh.bounded:
            sh = Shape("(%s & box(%s))" % (sh.t, num(1.2)), True, 2.1, sh.L)
        out.append("    return %s;" % sh.t)
        out.append("}")
        self.lines += out
        self.sfns.append((name, params, min(sh.R, 3.0), sh.L))

    def blocks(self):
        if self.chance(0.4):
            d = self.u(4.5, 7.0)
            a = self.u(0, 2 * math.pi)
            y = self.u(0.5, 3.0)
            self.lines.append("camera { from: [%s, %s, %s]; at: [0, %s, 0]; fov: %s; }" % (
                num(d * math.sin(a)), num(y), num(d * math.cos(a)), num(self.u(-0.2, 0.3)),
                num(self.u(35, 60))))
        for _ in range(self.r.choice([0, 0, 1, 1, 2])):
            parts = []
            if self.chance(0.7):
                parts.append("dir: [%s, %s, %s];" % (num(self.u(-1, 1)), num(self.u(-2, -0.5)), num(self.u(-1, 1))))
            else:
                parts.append("pos: [%s, %s, %s];" % (num(self.u(-3, 3)), num(self.u(2, 4)), num(self.u(-3, 3))))
                parts.append("intensity: %s;" % num(self.u(5, 15)))
            if self.chance(0.4):
                parts.append("color: %s;" % self.colour())
            if self.chance(0.4):
                parts.append("shadow: %s;" % self.pick(["hard", "soft(%d)" % self.r.randint(4, 32)]))
            self.lines.append("light { %s }" % " ".join(parts))
        if self.chance(0.3):
            parts = ["background: %s;" % self.colour()]
            if self.chance(0.3):
                parts.append("ao: %d;" % self.r.randint(2, 5))
            if self.chance(0.3):
                parts.append("fog: %s;" % num(self.u(0.01, 0.05)))
            if self.chance(0.15) and not any(x.startswith("ao") for x in parts):
                parts.append("aa: 2;")
            if self.chance(0.2):
                parts.append("max_steps: %d;" % self.r.randint(128, 512))
            self.lines.append("render { %s }" % " ".join(parts))

    def program(self, seed, k):
        self.lines = ["// generated by tests/corpus/gen.py %d (program %d)" % (seed, k)]
        if self.noise:
            self.lines.append('import "noise";')
        sc = Scope()
        self.top_lets(sc)
        for _ in range(self.r.choice([0, 1, 1, 2])):
            self.point_fn(sc)
        for _ in range(self.r.choice([0, 1, 1, 2])):
            self.shape_fn(sc)
        for _ in range(self.r.randint(1, 3)):
            n = self.name(self.pick(["shape", "body", "part", "thing", "obj"]))
            if self.chance(0.5):
                sh = self.field_literal(sc, 1)
            else:
                sh = self.shape(sc, 1, allow_colour=True)
            self.lines.append("let %s = %s;" % (n, sh.t))
            sc.shapes.append((n, sh))
        # a function no shape called yet gets a shape of its own
        for f in self.pfns:
            if f[0] not in self.used:
                fsc = Scope(sc, point="p", in_field=True)
                n = self.name("use")
                if f[3]:
                    e = self.call_pfn(fsc, f)
                    L = e.L
                    body = e.t
                    bnd = e.bounded
                else:
                    e = self.call_pfn(fsc, f)
                    amp = min(0.1, 0.15 / max(e.amp(), 1e-3))
                    body = "length(p) - %s + %s * %s" % (num(self.u(0.4, 0.8)), num(amp), e.t)
                    L = 1 + float(num(amp)) * e.L * 1.01
                    bnd = True
                decl = ".lipschitz(%s)" % num(math.ceil(L * 110) / 100) if L > 1.0001 else ""
                self.lines.append("let %s = sdf(p) { return %s; }%s;" % (n, body, decl))
                sc.shapes.append((n, Shape(n, bnd, 3.0 if bnd else INF, L)))
        for f in self.sfns:
            if f[0] not in self.used:
                n = self.name("use")
                sh = self.method(sc, self.call_sfn(sc, 1.0), translate=True)
                self.lines.append("let %s = %s;" % (n, sh.t))
                sc.shapes.append((n, sh))
        self.blocks()
        names = sc.all_shapes()
        root = Shape(names[-1][0], names[-1][1].bounded, names[-1][1].R, names[-1][1].L)
        for n, sh in names[:-1]:
            if self.chance(0.9):
                op = self.pick(["|", "|", "|", "-", "smooth_union", "smooth_union"])
                if op == "smooth_union":
                    root = Shape("smooth_union(%s, %s, %s)" % (root.t, n, num(self.u(0.05, 0.3))),
                                 root.bounded and sh.bounded, max(root.R, sh.R))
                else:
                    bnd = (root.bounded and sh.bounded) if op == "|" else \
                          (root.bounded or sh.bounded) if op == "&" else root.bounded
                    root = Shape("%s %s %s" % (root.t, op, n), bnd, max(root.R, sh.R))
        scene = root.t
        if not root.bounded or root.R > 4.0 or self.chance(0.1):
            lim = self.pick(["box(%s)" % num(self.u(1.5, 2.5)), "sphere(%s)" % num(self.u(1.8, 2.8))])
            scene = "intersect(%s, %s)" % (scene, lim) if self.chance(0.3) else "(%s) & %s" % (scene, lim)
        if self.chance(0.3):
            scene = "(%s).color(%s)" % (scene, self.colour())
        self.lines.append("scene %s;" % scene)
        return "\n".join(self.lines) + "\n"


def apply(shape, q):
    """The shape applied to the point q: `s(q)`, parenthesised when s is
    not a name or a call."""
    if shape.isidentifier() or (shape[0].isalpha() and shape.endswith(")") and not shape.startswith("sdf(")):
        return "%s(%s)" % (shape, q)
    return "(%s)(%s)" % (shape, q)


def generate(seed, k):
    """Program k of seed: regenerated until it fits in MAX_LINES lines."""
    for attempt in range(20):
        g = Gen(seed * 1000 + attempt, k)
        text = g.program(seed, k)
        if text.count("\n") <= MAX_LINES and max(len(x) for x in text.split("\n")) <= MAX_COLS:
            return text
    return text


def main():
    if len(sys.argv) not in (4, 5):
        sys.stderr.write("usage: gen.py SEED N OUTDIR [K]\n")
        sys.exit(2)
    seed, n, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    os.makedirs(out, exist_ok=True)
    ks = [int(sys.argv[4])] if len(sys.argv) == 5 else range(n)
    for k in ks:
        with open(os.path.join(out, "c_%d_%d.sdf" % (seed, k)), "w") as f:
            f.write(generate(seed, k))


if __name__ == "__main__":
    main()
