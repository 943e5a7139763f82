#!/usr/bin/env python3
"""closed_form.py BUILD_DIR: the stdlib against closed forms.

For every exact primitive, every rigid motion (translate, rotate,
rotate_x/y/z, scale, mirror) and the operators whose formula docs/language.md
§11 fixes (booleans, smooth blends with k = 0 and k > 0, round, onion, elongate,
repeat, twist, bend, displace, ...), this writes a one-line scene to a
temporary folder, asks `BUILD_DIR/sdfc --at x,y,z ... scene.sdf` for the
distance at 1,000 seeded random points in one run, and compares it with the
same distance computed here in double precision, by a method of its own where
there is one (convex polytopes by their faces, solids of revolution by their
sections, curves by their pieces), to 1e-5 * max(1, |d|).

Prints one line per case with its largest error, then `N passed, M failed`;
exits 1 when any case failed (or sdfc could not run it).
"""
import math
import os
import random
import subprocess
import sys
import tempfile

NPOINTS = 1000
SEED = 20261213
TOL = 1e-5

# ---- small vector algebra --------------------------------------------------


def add(a, b): return tuple(x + y for x, y in zip(a, b))
def sub(a, b): return tuple(x - y for x, y in zip(a, b))
def mul(a, s): return tuple(x * s for x in a)
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def norm(a): return math.sqrt(dot(a, a))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def clamp(x, lo, hi): return max(lo, min(hi, x))


def seg_dist(p, a, b):
    """Distance from p to the segment a-b (any dimension)."""
    ab = sub(b, a)
    L2 = dot(ab, ab)
    t = 0.0 if L2 == 0 else clamp(dot(sub(p, a), ab) / L2, 0.0, 1.0)
    return norm(sub(p, add(a, mul(ab, t))))


def matvec(m, v): return tuple(dot(row, v) for row in m)
def transpose(m): return tuple(tuple(m[j][i] for j in range(3)) for i in range(3))


def rot_x(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return ((1, 0, 0), (0, c, -s), (0, s, c))


def rot_y(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return ((c, 0, s), (0, 1, 0), (-s, 0, c))


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return ((c, -s, 0), (s, c, 0), (0, 0, 1))


def rot_axis(axis, deg):
    """The right-handed rotation about axis, by the unit quaternion."""
    n = norm(axis)
    x, y, z = (c / n for c in axis)
    h = math.radians(deg) / 2
    w, x, y, z = math.cos(h), x * math.sin(h), y * math.sin(h), z * math.sin(h)
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def moved(f, m):
    """The field of shape f turned by the rotation matrix m: f(m^T p)."""
    mt = transpose(m)
    return lambda p: f(matvec(mt, p))

# ---- convex polytopes, by their faces ----------------------------------------


def polytope(faces):
    """Signed distance to a convex polytope given by its faces (vertex lists)."""
    centre = mul(tuple(map(sum, zip(*[v for f in faces for v in f]))),
                 1.0 / sum(len(f) for f in faces))
    planes = []
    for f in faces:
        n = cross(sub(f[1], f[0]), sub(f[2], f[0]))
        n = mul(n, 1 / norm(n))
        if dot(n, sub(f[0], centre)) < 0:
            n = mul(n, -1)
        planes.append((n, f))

    def dist(p):
        unsigned = math.inf
        for n, f in planes:
            h = dot(n, sub(p, f[0]))
            q = sub(p, mul(n, h))           # projection on the face's plane
            inside = True
            for i in range(len(f)):
                a, b = f[i], f[(i + 1) % len(f)]
                # the projection is inside the face when it is on the same
                # side of every edge as the face's own centre
                c = mul(tuple(map(sum, zip(*f))), 1.0 / len(f))
                e = sub(b, a)
                if dot(cross(e, sub(q, a)), n) * dot(cross(e, sub(c, a)), n) < 0:
                    inside = False
            if inside:
                d = abs(h)
            else:
                d = min(seg_dist(p, f[i], f[(i + 1) % len(f)]) for i in range(len(f)))
            unsigned = min(unsigned, d)
        outside = any(dot(n, sub(p, f[0])) > 0 for n, f in planes)
        return unsigned if outside else -unsigned
    return dist


def prism(poly_xz, h):
    """The prism over a convex polygon of the xz-plane, |y| <= h."""
    bottom = [(x, -h, z) for x, z in poly_xz]
    top = [(x, h, z) for x, z in poly_xz]
    sides = [[bottom[i], bottom[(i + 1) % len(bottom)], top[(i + 1) % len(top)], top[i]]
             for i in range(len(bottom))]
    return polytope([bottom, top] + sides)

# ---- solids of revolution about y, by their sections ----------------------------


def section_polygon(poly):
    """Signed 2D distance to a convex polygon (list of (u, v))."""
    def dist(q):
        d = min(seg_dist(q, poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly)))
        c = mul(tuple(map(sum, zip(*poly))), 1.0 / len(poly))
        inside = True
        for i in range(len(poly)):
            a, b = poly[i], poly[(i + 1) % len(poly)]
            e = sub(b, a)
            s1 = e[0] * (q[1] - a[1]) - e[1] * (q[0] - a[0])
            s2 = e[0] * (c[1] - a[1]) - e[1] * (c[0] - a[0])
            if s1 * s2 <= 0:
                inside = False
        return -d if inside else d
    return dist


def revolve(sec):
    return lambda p: sec((math.hypot(p[0], p[2]), p[1]))


def disc_hull(c1, r1, c2, r2):
    """Signed distance to the convex hull of two discs: the union of the
    discs interpolated between them, min over t of |q - c(t)| - r(t), a
    convex function of t (ternary search)."""
    def f(q, t):
        c = add(mul(c1, 1 - t), mul(c2, t))
        return norm(sub(q, c)) - (r1 * (1 - t) + r2 * t)

    def dist(q):
        lo, hi = 0.0, 1.0
        for _ in range(200):
            m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
            if f(q, m1) < f(q, m2):
                hi = m2
            else:
                lo = m1
        return min(f(q, 0.0), f(q, 1.0), f(q, (lo + hi) / 2))
    return dist

# ---- the closed forms ------------------------------------------------------------------


def sphere(r): return lambda p: norm(p) - r


def box(b):
    def d(p):
        q = tuple(abs(x) - y for x, y in zip(p, b))
        if max(q) > 0:
            return norm(tuple(max(x, 0.0) for x in q))
        return max(q)
    return d


def torus(R, r): return lambda p: math.hypot(math.hypot(p[0], p[2]) - R, p[1]) - r


def cylinder(r, h):
    def d(p):
        rho = math.hypot(p[0], p[2])
        if rho <= r and abs(p[1]) <= h:
            return -min(r - rho, h - abs(p[1]))
        return math.hypot(max(rho - r, 0.0), max(abs(p[1]) - h, 0.0))
    return d


def octahedron(s):
    verts = [(s, 0, 0), (-s, 0, 0), (0, s, 0), (0, -s, 0), (0, 0, s), (0, 0, -s)]
    faces = [[(sx * s, 0, 0), (0, sy * s, 0), (0, 0, sz * s)]
             for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)]
    del verts
    return polytope(faces)


def pyramid(b, h):
    base = [(-b, 0, -b), (b, 0, -b), (b, 0, b), (-b, 0, b)]
    apex = (0, h, 0)
    faces = [base] + [[base[i], base[(i + 1) % 4], apex] for i in range(4)]
    return polytope(faces)


def hex_prism(r, h):
    R = r / math.cos(math.radians(30))
    poly = [(R * math.cos(math.radians(30 + 60 * k)), R * math.sin(math.radians(30 + 60 * k)))
            for k in range(6)]
    return prism(poly, h)


def tri_prism(r, h):
    c = math.sqrt(3) * r
    return prism([(-c, -r), (c, -r), (0, 2 * r)], h)


def rhombus(a, b, h): return prism([(a, 0), (0, b), (-a, 0), (0, -b)], h)


def capsule(a, b, r): return lambda p: seg_dist(p, a, b) - r


def cylinder_between(a, b, r):
    """The cylinder from a to b in its own frame: (radius, height) about the axis."""
    m = mul(add(a, b), 0.5)
    u = mul(sub(b, a), 1 / norm(sub(b, a)))
    h = norm(sub(b, a)) / 2

    def d(p):
        q = sub(p, m)
        y = dot(q, u)
        return cylinder(r, h)((norm(sub(q, mul(u, y))), y, 0.0))
    return d


def triangle(a, b, c):
    """Unsigned distance to a triangle: one face of a polytope, both sides."""
    face = [a, b, c]
    n = cross(sub(b, a), sub(c, a))
    n = mul(n, 1 / norm(n))
    # a flat polytope is not closed, so measure to the face directly
    def d(p):
        h = dot(n, sub(p, a))
        q = sub(p, mul(n, h))
        centre = mul(add(add(a, b), c), 1 / 3)
        inside = all(dot(cross(sub(face[(i + 1) % 3], face[i]), sub(q, face[i])), n) *
                     dot(cross(sub(face[(i + 1) % 3], face[i]), sub(centre, face[i])), n) >= 0
                     for i in range(3))
        if inside:
            return abs(h)
        return min(seg_dist(p, face[i], face[(i + 1) % 3]) for i in range(3))
    return d


def plane(n, h): return lambda p: dot(p, mul(n, 1 / norm(n))) + h


def capped_cone(r1, r2, h):
    poly = [(-r1, -h), (r1, -h), (r2, h), (-r2, h)]
    if r2 == 0:
        poly = [(-r1, -h), (r1, -h), (0, h)]
    return revolve(section_polygon(poly))


def cone(r, h):
    f = capped_cone(r, 0.0, h / 2)
    return lambda p: f((p[0], p[1] - h / 2, p[2]))


def round_cone(r1, r2, h):
    sec = disc_hull((0.0, 0.0), r1, (0.0, h), r2)
    return revolve(sec)


def solid_angle(deg, r):
    th = math.radians(deg)
    end = (r * math.sin(th), r * math.cos(th))

    def sec(q):
        ang = math.atan2(q[0], q[1])          # angle from +y, q[0] >= 0
        within = ang <= th
        d_arc = abs(norm(q) - r) if within else norm(sub(q, end))
        d_seg = seg_dist(q, (0.0, 0.0), end)
        inside = within and norm(q) < r
        d = min(d_arc, d_seg)
        return -d if inside else d
    return revolve(sec)


def cut_sphere(r, h):
    """The boundary of the section, minimised numerically: the arc from the
    rim angle up to the top (sampled, then refined by golden sections) and
    the flat cap; the sign from the region's definition."""
    a0 = math.asin(h / r)
    rim = (math.sqrt(r * r - h * h), h)

    def arc(q, phi): return math.hypot(q[0] - r * math.cos(phi), q[1] - r * math.sin(phi))

    def sec(q):
        n = 400
        ks = [a0 + (math.pi / 2 - a0) * i / n for i in range(n + 1)]
        best = min(range(n + 1), key=lambda i: arc(q, ks[i]))
        lo, hi = ks[max(best - 1, 0)], ks[min(best + 1, n)]
        g = (math.sqrt(5) - 1) / 2
        for _ in range(100):
            m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
            if arc(q, m1) < arc(q, m2):
                hi = m2
            else:
                lo = m1
        d = min(arc(q, (lo + hi) / 2), arc(q, ks[best]), seg_dist(q, (0.0, h), rim))
        inside = math.hypot(*q) < r and q[1] > h
        return -d if inside else d
    return revolve(sec)


def arc_dist(p, R, th):
    """Distance from p to the arc of radius R in the xy-plane, |angle from +y| <= th."""
    ang = math.atan2(p[0], p[1])
    if abs(ang) <= th:
        return math.hypot(math.hypot(p[0], p[1]) - R, p[2])
    ends = [(R * math.sin(th), R * math.cos(th), 0.0), (-R * math.sin(th), R * math.cos(th), 0.0)]
    return min(norm(sub(p, e)) for e in ends)


def capped_torus(R, r, deg):
    th = math.radians(deg)
    return lambda p: arc_dist(p, R, th) - r


def link(le, R, r):
    def d(p):
        x, y, z = p
        segs = min(seg_dist(p, (R, -le, 0), (R, le, 0)), seg_dist(p, (-R, -le, 0), (-R, le, 0)))
        # the upper half circle about (0, le) and the lower one about (0, -le)
        up = arc_dist((x, y - le, z), R, math.pi / 2)
        down = arc_dist((x, -(y + le), z), R, math.pi / 2)
        return min(segs, up, down) - r
    return d


def box_frame(b, t):
    """The union of the 12 edge bars, each a box of cross-section t x t."""
    w = t / 2
    bars = []
    for s1 in (1, -1):
        for s2 in (1, -1):
            bars.append(translate(box((b[0], w, w)), (0, s1 * (b[1] - w), s2 * (b[2] - w))))
            bars.append(translate(box((w, b[1], w)), (s1 * (b[0] - w), 0, s2 * (b[2] - w))))
            bars.append(translate(box((w, w, b[2])), (s1 * (b[0] - w), s2 * (b[1] - w), 0)))
    return lambda p: min(f(p) for f in bars)


def ellipsoid(r):
    def d(p):
        k0 = norm(tuple(x / y for x, y in zip(p, r)))
        k1 = norm(tuple(x / (y * y) for x, y in zip(p, r)))
        return (k0 - 1) * min(r) if k0 < 1 else k0 * (k0 - 1) / k1
    return d


def translate(f, v): return lambda p: f(sub(p, v))
def scale(f, s): return lambda p: s * f(mul(p, 1 / s))


def smooth_min(a, b, k):
    if k <= 0:
        return min(a, b)
    return min(a, b) - k / 4 * max(0.0, 1 - abs(a - b) / k) ** 2


def smooth_max(a, b, k): return -smooth_min(-a, -b, k)


def twist(f, k):
    def d(p):
        c, s = math.cos(k * p[1]), math.sin(k * p[1])
        return f((c * p[0] - s * p[2], p[1], s * p[0] + c * p[2]))
    return d


def bend(f, k):
    def d(p):
        c, s = math.cos(k * p[0]), math.sin(k * p[0])
        return f((c * p[0] + s * p[1], -s * p[0] + c * p[1], p[2]))
    return d


def nearest_int(x): return math.floor(x + 0.5)


def repeat(f, period, n=None):
    def d(p):
        q = []
        for x, c, i in zip(p, period, range(3)):
            if c == 0:
                q.append(x)
                continue
            k = nearest_int(x / c)
            if n is not None:
                k = clamp(k, -n[i], n[i])
            q.append(x - c * k)
        return f(tuple(q))
    return d


def repeat_polar(f, n):
    sector = 2 * math.pi / n

    def d(p):
        a = math.atan2(-p[2], p[0])
        k = nearest_int(a / sector)
        return moved(f, rot_y(math.degrees(k * sector)))(p)
    return d


# ---- 2D shapes (sections of the xy-plane) and what is made of them --------------


def polygon_2d(verts):
    """Signed distance in the xy-plane to a simple polygon (convex or not):
    the nearest edge, negative inside by the even-odd rule of a ray to +x."""
    def dist(p):
        q = (p[0], p[1])
        n = len(verts)
        d = min(seg_dist(q, verts[i], verts[(i + 1) % n]) for i in range(n))
        inside = False
        for i in range(n):
            (x1, y1), (x2, y2) = verts[i], verts[(i + 1) % n]
            if (y1 > q[1]) != (y2 > q[1]):
                x = x1 + (q[1] - y1) * (x2 - x1) / (y2 - y1)
                if x > q[0]:
                    inside = not inside
        return -d if inside else d
    return dist


def regular_polygon_2d(n, r):
    # a flat side at the bottom: the vertices either side of -90 degrees
    return polygon_2d([(r * math.cos(-math.pi / 2 + math.pi / n + 2 * math.pi * k / n),
                        r * math.sin(-math.pi / 2 + math.pi / n + 2 * math.pi * k / n))
                       for k in range(n)])


def star_2d(n, r, inner):
    verts = []
    for k in range(2 * n):
        rad = r if k % 2 == 0 else inner
        a = math.pi / 2 - k * math.pi / n       # from +y, clockwise
        verts.append((rad * math.cos(a), rad * math.sin(a)))
    return polygon_2d(verts)


def arc_2d(R, deg, t):
    ends = [(R * math.sin(math.radians(s * deg)), R * math.cos(math.radians(s * deg))) for s in (-1, 1)]

    def dist(p):
        q = (p[0], p[1])
        off = abs(math.degrees(math.atan2(q[0], q[1])))   # angle from +y
        if off <= deg:
            d = abs(math.hypot(*q) - R)
        else:
            d = min(norm(sub(q, e)) for e in ends)
        return d - t
    return dist


def extrude_xy(f2, h):
    """The solid |z| <= h over a 2D section: the distance to a capped prism,
    from the section's distance d and the height excess |z| - h."""
    def dist(p):
        d, e = f2(p), abs(p[2]) - h
        if d <= 0 and e <= 0:
            return max(d, e)
        return math.hypot(max(d, 0), max(e, 0))
    return dist


def infinite_cone(deg):
    u = (math.sin(math.radians(deg)), math.cos(math.radians(deg)))

    def dist(p):
        q = (math.hypot(p[0], p[2]), p[1])
        d = seg_dist(q, (0, 0), mul(u, 1e4))       # the side, as a long segment
        inside = q[1] > 0 and math.degrees(math.atan2(q[0], q[1])) < deg
        return -d if inside else d
    return dist


def mat3_text(m):
    """An sdfc mat3 of the rows-of-tuples matrix m: its columns, in order."""
    cols = ["[%.12g, %.12g, %.12g]" % (m[0][j], m[1][j], m[2][j]) for j in range(3)]
    return "mat3(%s)" % ", ".join(cols)


# ---- the cases: (name, sdfc expression, closed form) ---------------------------------------

S = sphere(0.8)
B = box((0.6, 0.4, 0.9))
A = translate(sphere(0.7), (0.4, 0.1, 0))
C = box((0.5, 0.5, 0.5))
BX = "box([0.6, 0.4, 0.9])"
AX = "sphere(0.7).translate([0.4, 0.1, 0])"
CX = "box([0.5, 0.5, 0.5])"

CASES = [
    # exact primitives
    ("sphere", "sphere(0.8)", S),
    ("sphere r=0", "sphere(0)", sphere(0.0)),
    ("box", BX, B),
    ("box flat", "box([1, 0, 0.5])", box((1, 0, 0.5))),
    ("round_box", "round_box([0.6, 0.4, 0.9], 0.15)", lambda p: box((0.45, 0.25, 0.75))(p) - 0.15),
    ("torus", "torus(1.2, 0.3)", torus(1.2, 0.3)),
    ("capped_torus", "capped_torus(1, 0.2, 120)", capped_torus(1, 0.2, 120)),
    ("capped_torus small", "capped_torus(0.9, 0.15, 35)", capped_torus(0.9, 0.15, 35)),
    ("link", "link(0.4, 0.5, 0.15)", link(0.4, 0.5, 0.15)),
    ("capsule", "capsule([-0.5, -0.3, 0.2], [0.7, 0.4, -0.1], 0.3)",
     capsule((-0.5, -0.3, 0.2), (0.7, 0.4, -0.1), 0.3)),
    ("capsule a=b", "capsule([0.2, 0, 0], [0.2, 0, 0], 0.5)", capsule((0.2, 0, 0), (0.2, 0, 0), 0.5)),
    ("cylinder", "cylinder(0.6, 0.9)", cylinder(0.6, 0.9)),
    ("cylinder a-b", "cylinder([-0.4, -0.6, 0.3], [0.5, 0.8, -0.2], 0.35)",
     cylinder_between((-0.4, -0.6, 0.3), (0.5, 0.8, -0.2), 0.35)),
    ("triangle", "triangle([-0.8, -0.2, 0.1], [0.9, 0.1, -0.4], [0.1, 1.0, 0.6])",
     triangle((-0.8, -0.2, 0.1), (0.9, 0.1, -0.4), (0.1, 1.0, 0.6))),
    ("rounded_cylinder", "rounded_cylinder(0.6, 0.9, 0.2)", lambda p: cylinder(0.4, 0.7)(p) - 0.2),
    ("cone", "cone(0.7, 1.5)", cone(0.7, 1.5)),
    ("capped_cone", "capped_cone(0.8, 0.3, 0.7)", capped_cone(0.8, 0.3, 0.7)),
    ("capped_cone widening", "capped_cone(0.2, 0.9, 0.6)", capped_cone(0.2, 0.9, 0.6)),
    ("round_cone", "round_cone(0.5, 0.2, 1.2)", round_cone(0.5, 0.2, 1.2)),
    ("round_cone widening", "round_cone(0.2, 0.6, 1.0)", round_cone(0.2, 0.6, 1.0)),
    ("plane", "plane([1, 2, -0.5], 0.3)", plane((1, 2, -0.5), 0.3)),
    ("cut_sphere dome", "cut_sphere(1, 0)", cut_sphere(1, 0)),
    ("cut_sphere high", "cut_sphere(1.2, 0.6)", cut_sphere(1.2, 0.6)),
    ("cut_sphere low", "cut_sphere(0.9, -0.5)", cut_sphere(0.9, -0.5)),
    ("octahedron", "octahedron(1.1)", octahedron(1.1)),
    ("pyramid", "pyramid(0.6, 1.3)", pyramid(0.6, 1.3)),
    ("hex_prism", "hex_prism(0.7, 0.5)", hex_prism(0.7, 0.5)),
    ("tri_prism", "tri_prism(0.5, 0.8)", tri_prism(0.5, 0.8)),
    ("rhombus", "rhombus(0.9, 0.5, 0.3)", rhombus(0.9, 0.5, 0.3)),
    ("solid_angle", "solid_angle(40, 1.2)", solid_angle(40, 1.2)),
    ("solid_angle wide", "solid_angle(130, 1.0)", solid_angle(130, 1.0)),
    # bounds whose formula is fixed
    ("box_frame", "box_frame([0.8, 0.6, 0.7], 0.15)", box_frame((0.8, 0.6, 0.7), 0.15)),
    ("ellipsoid", "ellipsoid([1, 0.5, 0.7])", ellipsoid((1, 0.5, 0.7))),
    # rigid motions
    ("translate", "sphere(0.8).translate([0.3, -0.4, 1])", translate(S, (0.3, -0.4, 1))),
    ("rotate_x", "rotate_x(%s, 30)" % BX, moved(B, rot_x(30))),
    ("rotate_y", "rotate_y(%s, -50)" % BX, moved(B, rot_y(-50))),
    ("rotate_z", "rotate_z(%s, 75)" % BX, moved(B, rot_z(75))),
    ("rotate_y 90 takes +x to -z", "rotate_y(sphere(0.3).translate([1, 0, 0]), 90)",
     translate(sphere(0.3), (0, 0, -1))),
    ("rotate axis", "rotate(%s, [1, 2, 3], 40)" % BX, moved(B, rot_axis((1, 2, 3), 40))),
    ("rotate axis = y", "rotate(%s, [0, 2, 0], 25)" % BX, moved(B, rot_y(25))),
    ("scale", "scale(%s, 1.7)" % BX, box((1.02, 0.68, 1.53))),
    ("scale small", "scale(torus(1.2, 0.3), 0.4)", scale(torus(1.2, 0.3), 0.4)),
    ("mirror symmetric", "mirror(%s, [1, 1, 1])" % BX, B),
    ("mirror x", "mirror(%s, [1, 0, 0])" % AX,
     lambda p: A((abs(p[0]), p[1], p[2]))),
    # booleans and blends
    ("union", "%s | %s" % (AX, CX), lambda p: min(A(p), C(p))),
    ("union of three", "union(%s, %s, torus(1, 0.2))" % (AX, CX),
     lambda p: min(A(p), C(p), torus(1, 0.2)(p))),
    ("intersect", "%s & %s" % (AX, CX), lambda p: max(A(p), C(p))),
    ("subtract", "%s - %s" % (CX, AX), lambda p: max(C(p), -A(p))),
    ("smooth_union k=0", "smooth_union(%s, %s, 0)" % (AX, CX), lambda p: min(A(p), C(p))),
    ("smooth_intersect k=0", "smooth_intersect(%s, %s, 0)" % (AX, CX), lambda p: max(A(p), C(p))),
    ("smooth_subtract k=0", "smooth_subtract(%s, %s, 0)" % (CX, AX), lambda p: max(C(p), -A(p))),
    ("smooth_union", "smooth_union(%s, %s, 0.3)" % (AX, CX), lambda p: smooth_min(A(p), C(p), 0.3)),
    ("smooth_intersect", "smooth_intersect(%s, %s, 0.3)" % (AX, CX),
     lambda p: smooth_max(A(p), C(p), 0.3)),
    ("smooth_subtract", "smooth_subtract(%s, %s, 0.3)" % (CX, AX),
     lambda p: smooth_max(C(p), -A(p), 0.3)),
    ("morph", "morph(%s, %s, 0.3)" % (AX, CX), lambda p: 0.7 * A(p) + 0.3 * C(p)),
    ("complement", "complement(%s)" % AX, lambda p: -A(p)),
    # modifiers
    ("round", "round(%s, 0.2)" % BX, lambda p: B(p) - 0.2),
    ("onion", "onion(%s, 0.1)" % BX, lambda p: abs(B(p)) - 0.1),
    ("elongate", "elongate(sphere(0.5), [0.6, 0, 0.3])",
     lambda p: sphere(0.5)(sub(p, tuple(clamp(x, -h, h) for x, h in zip(p, (0.6, 0, 0.3)))))),
    ("stretch", "stretch(sphere(0.8), [2, 1, 0.5])",
     lambda p: S((p[0] / 2, p[1], p[2] / 0.5)) * 0.5),
    ("repeat", "repeat(sphere(0.4), [1.5, 0, 1.1])", repeat(sphere(0.4), (1.5, 0, 1.1))),
    ("repeat float period", "repeat(sphere(0.3), 1.3)", repeat(sphere(0.3), (1.3, 1.3, 1.3))),
    ("repeat limited", "repeat(sphere(0.3), [1, 1, 1], [1, 0, 2])",
     repeat(sphere(0.3), (1, 1, 1), (1, 0, 2))),
    ("repeat_polar", "repeat_polar(sphere(0.3).translate([1, 0.2, 0]), 7)",
     repeat_polar(translate(sphere(0.3), (1, 0.2, 0)), 7)),
    ("twist", "twist(%s, 1.3)" % BX, twist(B, 1.3)),
    ("bend", "bend(%s, 0.8)" % BX, bend(B, 0.8)),
    ("displace", "displace(%s, 0.1, 4)" % BX,
     lambda p: B(p) + 0.1 * math.sin(4 * p[0]) * math.sin(4 * p[1]) * math.sin(4 * p[2])),
    # infinite primitives, 2D shapes, revolve and extrude
    ("infinite_cylinder", "infinite_cylinder(0.6)", lambda p: math.hypot(p[0], p[2]) - 0.6),
    ("infinite_cone", "infinite_cone(30)", infinite_cone(30)),
    ("circle", "circle(0.7)", lambda p: math.hypot(p[0], p[1]) - 0.7),
    ("rectangle", "rectangle([0.8, 0.4])",
     polygon_2d([(-0.8, -0.4), (0.8, -0.4), (0.8, 0.4), (-0.8, 0.4)])),
    ("rounded_rectangle", "rounded_rectangle([0.8, 0.5], 0.2)",
     lambda p: polygon_2d([(-0.6, -0.3), (0.6, -0.3), (0.6, 0.3), (-0.6, 0.3)])(p) - 0.2),
    ("regular_polygon 3", "regular_polygon(3, 1.1)", regular_polygon_2d(3, 1.1)),
    ("regular_polygon 6", "regular_polygon(6, 0.9)", regular_polygon_2d(6, 0.9)),
    ("regular_polygon 7", "regular_polygon(7, 1.0)", regular_polygon_2d(7, 1.0)),
    ("star 5", "star(5, 1.2, 0.5)", star_2d(5, 1.2, 0.5)),
    ("star 3", "star(3, 1.0, 0.3)", star_2d(3, 1.0, 0.3)),
    ("arc", "arc(1.0, 120, 0.1)", arc_2d(1.0, 120, 0.1)),
    ("arc narrow", "arc(0.8, 35, 0.05)", arc_2d(0.8, 35, 0.05)),
    ("segment", "segment([-0.5, -0.2], [0.7, 0.6])", lambda p: seg_dist((p[0], p[1]), (-0.5, -0.2), (0.7, 0.6))),
    ("revolve circle = torus", "revolve(circle(0.3), 1.1)", torus(1.1, 0.3)),
    ("revolve rectangle", "revolve(rectangle([0.2, 0.5]), 0.8)",
     revolve(section_polygon([(0.6, -0.5), (1.0, -0.5), (1.0, 0.5), (0.6, 0.5)]))),
    ("extrude hexagon", "extrude(regular_polygon(6, 0.9), 0.4)", extrude_xy(regular_polygon_2d(6, 0.9), 0.4)),
    ("extrude star", "extrude(star(5, 1.2, 0.5), 0.3)", extrude_xy(star_2d(5, 1.2, 0.5), 0.3)),
    # more blends
    ("smooth_union of three", "smooth_union(%s, %s, torus(1, 0.2), 0.25)" % (AX, CX),
     lambda p: smooth_min(smooth_min(A(p), C(p), 0.25), torus(1, 0.2)(p), 0.25)),
    ("xor", "xor(%s, %s)" % (AX, CX), lambda p: max(min(A(p), C(p)), -max(A(p), C(p)))),
    ("chamfer_union", "chamfer_union(%s, %s, 0.2)" % (AX, CX),
     lambda p: min(A(p), C(p), (A(p) + C(p) - 0.2) / math.sqrt(2))),
    ("chamfer_intersect", "chamfer_intersect(%s, %s, 0.2)" % (AX, CX),
     lambda p: max(A(p), C(p), (A(p) + C(p) + 0.2) / math.sqrt(2))),
    ("round_union", "round_union(%s, %s, 0.25)" % (AX, CX),
     lambda p: max(0.25, min(A(p), C(p))) - math.hypot(max(0.25 - A(p), 0), max(0.25 - C(p), 0))),
    ("round_intersect", "round_intersect(%s, %s, 0.25)" % (AX, CX),
     lambda p: min(-0.25, max(A(p), C(p))) + math.hypot(max(0.25 + A(p), 0), max(0.25 + C(p), 0))),
    # matrices: column-major, m * v the linear map (docs/language.md, "Matrices")
    ("mat3 rotation", "sdf(p) { return %s(transpose(%s) * p); }" % (BX, mat3_text(rot_axis((1, 2, 3), 40))),
     moved(B, rot_axis((1, 2, 3), 40))),
    ("mat3 row vector", "sdf(p) { return %s(p * %s); }" % (BX, mat3_text(rot_axis((1, 2, 3), 40))),
     moved(B, rot_axis((1, 2, 3), 40))),
    ("mat2 turn in xz", "sdf(p) { var q = p; let c = cos(radians(-50.0)); let s = sin(radians(-50.0)); "
     "q.xz = mat2(c, s, -s, c) * q.xz; return %s(q); }" % BX, moved(B, rot_y(-50))),
]


def points(rng):
    return [tuple(rng.uniform(-2.5, 2.5) for _ in range(3)) for _ in range(NPOINTS)]


def run_case(sdfc, folder, name, expr, f, pts):
    path = os.path.join(folder, "case.sdf")
    with open(path, "w") as out:
        out.write("// closed_form.py: %s\nscene %s;\n" % (name, expr))
    args = [sdfc]
    for p in pts:
        args += ["--at", "%.9g,%.9g,%.9g" % p]
    args.append(path)
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return None, "timed out"
    if r.returncode != 0:
        return None, "exit %d: %s" % (r.returncode, r.stderr.strip().splitlines()[:3])
    lines = r.stdout.split()
    if len(lines) != len(pts):
        return None, "%d values for %d points" % (len(lines), len(pts))
    worst, where = 0.0, None
    for p, text in zip(pts, lines):
        # the points as sdfc read them: the printed decimal values
        q = tuple(float("%.9g" % c) for c in p)
        want = f(q)
        try:
            got = float(text)
        except ValueError:
            return None, "not a number: %r" % text
        if math.isnan(got) or math.isnan(want):
            err = math.inf
        else:
            err = abs(got - want) / max(1.0, abs(want))
        if where is None or err > worst:
            worst, where = err, (q, got, want)
    return worst, where


def main():
    if len(sys.argv) != 2:
        print("usage: tests/closed_form.py BUILD_DIR", file=sys.stderr)
        return 2
    sdfc = os.path.join(sys.argv[1], "sdfc")
    if not os.access(sdfc, os.X_OK):
        print("closed_form.py: no %s (build first)" % sdfc, file=sys.stderr)
        return 2
    only = os.environ.get("CLOSED_FORM_ONLY")
    rng = random.Random(SEED)
    pts = points(rng)
    passed = failed = 0
    with tempfile.TemporaryDirectory(prefix="sdfc-closed-form-") as folder:
        for name, expr, f in CASES:
            if only and only not in name:
                continue
            worst, info = run_case(sdfc, folder, name, expr, f, pts)
            if worst is None:
                print("FAIL %-28s %s" % (name, info))
                failed += 1
            elif worst > TOL:
                q, got, want = info
                print("FAIL %-28s max error %.3g at (%.6g, %.6g, %.6g): sdfc %.9g, closed form %.9g"
                      % (name, worst, q[0], q[1], q[2], got, want))
                failed += 1
            else:
                print("ok   %-28s max error %.3g" % (name, worst))
                passed += 1
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
