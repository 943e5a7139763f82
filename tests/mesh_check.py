#!/usr/bin/env python3
"""mesh_check.py: what a triangle mesh is, checked on its own (tests/t_mesh.sh).

    mesh_check.py MESH [--points FILE]

MESH is a binary STL, an OBJ or a binary little-endian PLY (by extension).
Prints `name: value` lines:

    triangles, vertices          counts (an STL's vertices merged by exact
                                 coordinates, as its readers do)
    edges                        distinct undirected edges
    edges.open, edges.over       edges in fewer / more than two triangles
    edges.unoriented             edges whose two triangles run the same way
                                 (a consistently oriented mesh has each edge
                                 once in each direction)
    vertices.nonmanifold         vertices whose triangles do not form one fan
    triangles.degenerate         triangles of zero area (repeated vertices
                                 included)
    components                   connected pieces
    euler                        V - E + F
    volume                       signed, by the divergence theorem (positive
                                 when the normals point outward)
    colors                       1 when a PLY has red, green, blue per vertex
    bbox                         x0 y0 z0 x1 y1 z1

--points FILE writes the vertices, one "x,y,z" per line (for sdfc --at).
--fast skips the vertex fans (vertices.nonmanifold is then not printed).
--box BX,BY,BZ: for the box of those half-extents at the origin, whether
its sharp features are kept:
    box.corner_max     the largest distance from a corner to its nearest vertex
    box.edge_gap_max   along each of the 12 edges, the vertices within 1e-5 of
                       it, and the longest stretch of the edge without one
                       (ends included): a cell's length when every cell along
                       the edge put its vertex on it
"""
import math
import struct
import sys


def read_stl(path):
    data = open(path, "rb").read()
    (n,) = struct.unpack_from("<I", data, 80)
    if len(data) != 84 + 50 * n:
        raise SystemExit("%s: %d bytes, a binary STL of %d facets has %d" % (path, len(data), n, 84 + 50 * n))
    index, verts, tris = {}, [], []
    for t in range(n):
        vals = struct.unpack_from("<12f", data, 84 + 50 * t)
        tri = []
        for k in range(3):
            p = vals[3 + 3 * k: 6 + 3 * k]
            if p not in index:
                index[p] = len(verts)
                verts.append(p)
            tri.append(index[p])
        tris.append(tuple(tri))
    return verts, tris, False


def read_obj(path):
    verts, tris = [], []
    for line in open(path):
        f = line.split()
        if not f or f[0].startswith("#"):
            continue
        if f[0] == "v":
            verts.append(tuple(float(x) for x in f[1:4]))
        elif f[0] == "f":
            idx = [int(x.split("/")[0]) - 1 for x in f[1:]]
            if len(idx) != 3:
                raise SystemExit("%s: a face of %d vertices" % (path, len(idx)))
            tris.append(tuple(idx))
    return verts, tris, False


def read_ply(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").splitlines()
    if header[0] != "ply" or header[1] != "format binary_little_endian 1.0":
        raise SystemExit("%s: not a binary little-endian PLY" % path)
    elements, cur = [], None
    for line in header[2:]:
        f = line.split()
        if f[0] == "element":
            cur = [f[1], int(f[2]), []]
            elements.append(cur)
        elif f[0] == "property":
            cur[2].append(f[1:])
    sizes = {"float": ("f", 4), "uchar": ("B", 1), "int": ("i", 4), "uint": ("I", 4)}
    off, verts, tris, colors = end, [], [], False
    for name, count, props in elements:
        if name == "vertex":
            names = [p[-1] for p in props]
            fmt = "<" + "".join(sizes[p[0]][0] for p in props)
            size = struct.calcsize(fmt)
            colors = all(c in names for c in ("red", "green", "blue"))
            for i in range(count):
                vals = struct.unpack_from(fmt, data, off)
                off += size
                verts.append(tuple(vals[names.index(c)] for c in "xyz"))
        elif name == "face":
            kind = props[0]
            if kind[0] != "list":
                raise SystemExit("%s: faces are not a list" % path)
            cf, cs = sizes[kind[1]]
            vf, vs = sizes[kind[2]]
            for i in range(count):
                (k,) = struct.unpack_from("<" + cf, data, off)
                off += cs
                idx = struct.unpack_from("<%d%s" % (k, vf), data, off)
                off += k * vs
                if k != 3:
                    raise SystemExit("%s: a face of %d vertices" % (path, k))
                tris.append(tuple(idx))
    if off != len(data):
        raise SystemExit("%s: %d bytes after the last element" % (path, len(data) - off))
    return verts, tris, colors


def box_features(verts, b):
    corner_max = 0.0
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                c = (sx * b[0], sy * b[1], sz * b[2])
                corner_max = max(corner_max, min(math.dist(c, p) for p in verts))
    gap_max = 0.0
    for axis in range(3):
        o1, o2 = (axis + 1) % 3, (axis + 2) % 3
        for s1 in (-1, 1):
            for s2 in (-1, 1):
                ts = [-b[axis], b[axis]]
                for p in verts:
                    if abs(p[o1] - s1 * b[o1]) < 1e-5 and abs(p[o2] - s2 * b[o2]) < 1e-5:
                        ts.append(p[axis])
                ts.sort()
                gap_max = max(gap_max, max(ts[i + 1] - ts[i] for i in range(len(ts) - 1)))
    return corner_max, gap_max


def analyse(verts, tris, fast):
    directed = {}
    undirected = {}
    degenerate = 0
    for t, (a, b, c) in enumerate(tris):
        pa, pb, pc = verts[a], verts[b], verts[c]
        u = [pb[i] - pa[i] for i in range(3)]
        v = [pc[i] - pa[i] for i in range(3)]
        cr = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
        if len({a, b, c}) < 3 or cr == (0.0, 0.0, 0.0):
            degenerate += 1
        for x, y in ((a, b), (b, c), (c, a)):
            directed[(x, y)] = directed.get((x, y), 0) + 1
            key = (min(x, y), max(x, y))
            undirected.setdefault(key, []).append(t)
    open_e = sum(1 for ts in undirected.values() if len(ts) < 2)
    over = sum(1 for ts in undirected.values() if len(ts) > 2)
    unoriented = sum(1 for (x, y), k in directed.items() if k > 1 or (y, x) not in directed)
    # vertex fans: the triangles around a vertex, joined by the edges they
    # share through it, must form one piece
    around = {}
    for t, tri in enumerate(tris):
        for v in tri:
            around.setdefault(v, []).append(t)
    nonmanifold = 0
    for v, ts in ([] if fast else around.items()):
        tset = set(ts)
        seen = {ts[0]}
        stack = [ts[0]]
        while stack:
            t = stack.pop()
            for w in tris[t]:
                if w == v:
                    continue
                for u in undirected.get((min(v, w), max(v, w)), []):
                    if u in tset and u not in seen:
                        seen.add(u)
                        stack.append(u)
        if len(seen) != len(ts):
            nonmanifold += 1
    # components (union-find over triangle vertices)
    parent = list(range(len(verts)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for a, b, c in tris:
        for x, y in ((a, b), (a, c)):
            rx, ry = find(x), find(y)
            if rx != ry:
                parent[rx] = ry
    used = {v for tri in tris for v in tri}
    comps = len({find(v) for v in used})
    vol = 0.0
    for a, b, c in tris:
        pa, pb, pc = verts[a], verts[b], verts[c]
        vol += (pa[0] * (pb[1] * pc[2] - pb[2] * pc[1]) - pa[1] * (pb[0] * pc[2] - pb[2] * pc[0])
                + pa[2] * (pb[0] * pc[1] - pb[1] * pc[0])) / 6.0
    r = {
        "triangles": len(tris), "vertices": len(used), "edges": len(undirected),
        "edges.open": open_e, "edges.over": over, "edges.unoriented": unoriented,
        "vertices.nonmanifold": nonmanifold, "triangles.degenerate": degenerate,
        "components": comps, "euler": len(used) - len(undirected) + len(tris), "volume": "%.9g" % vol,
    }
    if fast:
        del r["vertices.nonmanifold"]
    return r


def main():
    args = sys.argv[1:]
    points = None
    fast = "--fast" in args
    if fast:
        args.remove("--fast")
    box = None
    if "--box" in args:
        i = args.index("--box")
        box = [float(x) for x in args[i + 1].split(",")]
        del args[i:i + 2]
    if "--points" in args:
        i = args.index("--points")
        points = args[i + 1]
        del args[i:i + 2]
    if len(args) != 1:
        raise SystemExit(__doc__)
    path = args[0]
    ext = path.rsplit(".", 1)[-1].lower()
    reader = {"stl": read_stl, "obj": read_obj, "ply": read_ply}.get(ext)
    if not reader:
        raise SystemExit("%s: not .stl, .obj or .ply" % path)
    verts, tris, colors = reader(path)
    for k, v in analyse(verts, tris, fast).items():
        print("%s: %s" % (k, v))
    if box:
        corner_max, gap_max = box_features(verts, box)
        print("box.corner_max: %.3g" % corner_max)
        print("box.edge_gap_max: %.3g" % gap_max)
    print("colors: %d" % colors)
    if verts:
        lo = [min(p[i] for p in verts) for i in range(3)]
        hi = [max(p[i] for p in verts) for i in range(3)]
        print("bbox: %s" % " ".join("%.6g" % x for x in lo + hi))
    if points:
        with open(points, "w") as f:
            for p in verts:
                f.write("%.9g,%.9g,%.9g\n" % p)


if __name__ == "__main__":
    main()
