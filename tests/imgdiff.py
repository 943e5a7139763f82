#!/usr/bin/env python3
"""imgdiff.py: compare two 8-bit PNG images pixel by pixel (the image
cross-checks: GLSL on llvmpipe or in the browser vs the CPU render).

    imgdiff.py A.png B.png [--tol 8] [--min-frac 0.995] [--diff OUT.png]

Both images are compared as written (sRGB-encoded 8-bit): a pixel agrees
when every channel differs by at most --tol (out of 255).  Prints one line,
`agree: K/N (P%) max: D tol: T`, and exits 0 when at least --min-frac of the
pixels agree, 1 when not (writing --diff: disagreeing pixels red, the rest
the first image dimmed), 2 on bad input.  PNG is read and written with zlib
alone (8/16-bit grey, grey+alpha, RGB, RGBA, 8-bit palette; no interlace), so the tests
need no imaging library.
"""
import argparse
import struct
import sys
import zlib

CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def read_png(path):
    """Returns (width, height, rows): rows[j] a list of (r, g, b) 8-bit tuples."""
    with open(path, 'rb') as f:
        data = f.read()
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        raise ValueError(f'{path}: not a PNG file')
    pos, idat, ihdr, palette = 8, [], None, None
    while pos < len(data):
        n, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b'IHDR':
            ihdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'PLTE':
            palette = [tuple(body[i:i + 3]) for i in range(0, len(body) - 2, 3)]
        elif kind == b'IDAT':
            idat.append(body)
        elif kind == b'IEND':
            break
    if not ihdr:
        raise ValueError(f'{path}: no IHDR')
    w, h, depth, ctype, _, _, interlace = ihdr
    if ctype not in CHANNELS or depth not in (8, 16) or interlace or \
            (ctype == 3 and (depth != 8 or not palette)):
        raise ValueError(f'{path}: unsupported PNG (colour type {ctype}, depth {depth}, '
                         f'interlace {interlace})')
    nch = CHANNELS[ctype]
    bpp = nch * depth // 8
    stride = w * bpp
    raw = zlib.decompress(b''.join(idat))
    prev = bytearray(stride)
    rows = []
    for j in range(h):
        start = j * (stride + 1)
        ftype = raw[start]
        line = bytearray(raw[start + 1:start + 1 + stride])
        if ftype == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif ftype == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 255
        elif ftype == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif ftype == 4:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                upleft = prev[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + paeth(left, prev[i], upleft)) & 255
        elif ftype != 0:
            raise ValueError(f'{path}: bad filter {ftype} on row {j}')
        prev = line
        step = depth // 8                       # 16-bit: keep the high byte
        vals = line[::step] if step == 2 else line
        px = []
        for i in range(w):
            v = vals[i * nch:(i + 1) * nch]
            if ctype == 3:
                px.append(palette[v[0]])
            else:
                px.append((v[0], v[0], v[0]) if nch <= 2 else (v[0], v[1], v[2]))
        rows.append(px)
    return w, h, rows


def write_png(path, w, h, rows):
    raw = b''.join(b'\x00' + bytes(c for px in row for c in px) for row in rows)

    def chunk(kind, body):
        return (struct.pack('>I', len(body)) + kind + body +
                struct.pack('>I', zlib.crc32(kind + body) & 0xffffffff))

    with open(path, 'wb') as f:
        f.write(b'\x89PNG\r\n\x1a\n')
        f.write(chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b'IDAT', zlib.compress(raw, 6)))
        f.write(chunk(b'IEND', b''))


def compare(a, b, tol):
    """(agreeing pixels, total, max channel difference, mask of disagreeing)."""
    _, _, ra = a
    _, _, rb = b
    agree, worst, bad = 0, 0, []
    for row_a, row_b in zip(ra, rb):
        mask = []
        for pa, pb in zip(row_a, row_b):
            d = max(abs(pa[0] - pb[0]), abs(pa[1] - pb[1]), abs(pa[2] - pb[2]))
            worst = max(worst, d)
            mask.append(d > tol)
            agree += d <= tol
        bad.append(mask)
    return agree, a[0] * a[1], worst, bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('a')
    ap.add_argument('b')
    ap.add_argument('--tol', type=int, default=8)
    ap.add_argument('--min-frac', type=float, default=0.995)
    ap.add_argument('--diff')
    args = ap.parse_args()
    try:
        a, b = read_png(args.a), read_png(args.b)
    except (OSError, ValueError, zlib.error) as e:
        print(f'imgdiff: {e}')
        return 2
    if a[:2] != b[:2]:
        print(f'imgdiff: sizes differ: {a[0]}x{a[1]} and {b[0]}x{b[1]}')
        return 2
    agree, total, worst, bad = compare(a, b, args.tol)
    frac = agree / total if total else 0.0
    print(f'agree: {agree}/{total} ({100 * frac:.2f}%) max: {worst} tol: {args.tol}')
    ok = frac >= args.min_frac
    if not ok and args.diff:
        rows = []
        for row, mask in zip(a[2], bad):
            rows.append([(255, 0, 0) if m else tuple(c // 3 for c in px)
                         for px, m in zip(row, mask)])
        write_png(args.diff, a[0], a[1], rows)
        print(f'diff image: {args.diff}')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
