#!/usr/bin/env python3
"""exr_stats.py: what an EXR file holds, read without any imaging library
(so that a test of sdfc's EXR writer does not trust the library that wrote
it).

    exr_stats.py FILE.exr
    exr_stats.py --digest FILE.exr

Prints one line per channel, in the file's order:
`NAME TYPE min=X max=Y nonfinite=N count=C` (TYPE half, float or uint;
min and max over the finite values, `none` when there are none); with
--digest, `NAME TYPE WxH sha256=HEX` instead, HEX the hash of the
channel's values as stored, rows top to bottom, so that two files with
the same pixels print the same lines whatever else their headers hold
(OpenImageIO writes the time of writing).  Exit 0, or 2 when the file is
not a scanline EXR it can read.

Reads what OpenImageIO writes for sdfc: a single-part scanline image,
compression NONE, ZIPS or ZIP (OpenEXR's file layout, as its documentation
describes it: the header's attributes, the offset table, then chunks of
`y, size, data`; ZIP data is zlib's, with the bytes split in two halves and
a difference predictor applied before compression).
"""
import hashlib
import math
import struct
import sys
import zlib

TYPES = {0: ('uint', 4, '<I'), 1: ('half', 2, '<e'), 2: ('float', 4, '<f')}
LINES = {0: 1, 2: 1, 3: 16}             # compression -> scanlines per chunk


def header(data):
    if data[:4] != b'\x76\x2f\x31\x01':
        raise ValueError('not an EXR file')
    pos, attrs = 8, {}
    while data[pos] != 0:
        end = data.index(b'\0', pos)
        name = data[pos:end].decode()
        tend = data.index(b'\0', end + 1)
        kind = data[end + 1:tend].decode()
        size, = struct.unpack_from('<i', data, tend + 1)
        attrs[name] = (kind, data[tend + 5:tend + 5 + size])
        pos = tend + 5 + size
    return attrs, pos + 1


def channels(raw):
    out, pos = [], 0
    while raw[pos] != 0:
        end = raw.index(b'\0', pos)
        ptype, = struct.unpack_from('<i', raw, end + 1)
        out.append((raw[pos:end].decode(), ptype))
        pos = end + 1 + 16
    return out


def unzip(block, size):
    if len(block) == size:               # stored as is when it would not shrink
        return block
    t = bytearray(zlib.decompress(block))
    for i in range(1, len(t)):
        t[i] = (t[i - 1] + t[i] - 128) & 0xff
    half = (len(t) + 1) // 2
    out = bytearray(len(t))
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return bytes(out)


def main():
    digest = len(sys.argv) > 2 and sys.argv[1] == '--digest'
    if digest:
        del sys.argv[1]
    with open(sys.argv[1], 'rb') as f:
        data = f.read()
    attrs, pos = header(data)
    chans = channels(attrs['channels'][1])
    comp = attrs['compression'][1][0]
    if comp not in LINES:
        raise ValueError(f'compression {comp} is not read here')
    x0, y0, x1, y1 = struct.unpack('<4i', attrs['dataWindow'][1])
    w, h = x1 - x0 + 1, y1 - y0 + 1
    nchunks = (h + LINES[comp] - 1) // LINES[comp]
    offsets = struct.unpack_from(f'<{nchunks}Q', data, pos)
    stats = [[math.inf, -math.inf, 0, 0] for _ in chans]
    hashes = [hashlib.sha256() for _ in chans]
    for off in sorted(offsets, key=lambda o: struct.unpack_from('<i', data, o)[0]):
        y, size = struct.unpack_from('<ii', data, off)
        rows = min(LINES[comp], y1 - y + 1)
        want = rows * w * sum(TYPES[t][1] for _, t in chans)
        block = data[off + 8:off + 8 + size]
        px = block if comp == 0 else unzip(block, want)
        at = 0
        for _ in range(rows):
            for c, (_, t) in enumerate(chans):
                _, n, fmt = TYPES[t]
                s = stats[c]
                hashes[c].update(px[at:at + w * n])
                for (v,) in struct.iter_unpack(fmt, px[at:at + w * n]):
                    s[3] += 1
                    if math.isfinite(v):
                        s[0], s[1] = min(s[0], v), max(s[1], v)
                    else:
                        s[2] += 1
                at += w * n
    if digest:
        for (name, t), hsh in zip(chans, hashes):
            print(f'{name} {TYPES[t][0]} {w}x{h} sha256={hsh.hexdigest()}')
        return
    for (name, t), (lo, hi, bad, count) in zip(chans, stats):
        rng = f'min={lo:g} max={hi:g}' if lo <= hi else 'min=none max=none'
        print(f'{name} {TYPES[t][0]} {rng} nonfinite={bad} count={count}')


if __name__ == '__main__':
    try:
        main()
    except (OSError, ValueError, KeyError, IndexError, struct.error, zlib.error) as e:
        print(f'exr_stats.py: {sys.argv[1] if len(sys.argv) > 1 else ""}: {e}', file=sys.stderr)
        sys.exit(2)
