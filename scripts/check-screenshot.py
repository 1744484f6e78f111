#!/usr/bin/env python3
"""Read a PNG screenshot of a report (headless Chromium's) and print, as JSON, its size and,
for each band of BAND rows from the top, how many pixels are coloured: clearly neither white,
grey nor black (the largest and smallest of R, G, B differ by more than 60). Text and table
rules are grey; only the plots (their lines, heatmaps and colour bars) are coloured, so a band
without coloured pixels holds no drawn plot, and a page whose images failed to load has none.

    python3 scripts/check-screenshot.py SHOT.png [BAND]

Standard library only: the PNG is inflated with zlib and unfiltered here (8-bit RGB or RGBA,
not interlaced: what Chromium writes).
"""

import json
import struct
import sys
import zlib


def chunks(data):
    at = 8
    while at < len(data):
        (length,) = struct.unpack(">I", data[at : at + 4])
        kind = data[at + 4 : at + 8]
        yield kind, data[at + 8 : at + 8 + length]
        at += 12 + length


def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def rows(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise SystemExit(f"{path}: not a PNG")
    idat = b""
    for kind, body in chunks(data):
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
    if depth != 8 or colour not in (2, 6) or interlace:
        raise SystemExit(f"{path}: depth {depth}, colour type {colour}, interlace {interlace}")
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    previous = bytearray(stride)
    out = []
    at = 0
    for _ in range(height):
        kind = raw[at]
        line = bytearray(raw[at + 1 : at + 1 + stride])
        at += 1 + stride
        for i in range(stride):
            left = line[i - bpp] if i >= bpp else 0
            up = previous[i]
            corner = previous[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + left) & 255
            elif kind == 2:
                line[i] = (line[i] + up) & 255
            elif kind == 3:
                line[i] = (line[i] + ((left + up) >> 1)) & 255
            elif kind == 4:
                line[i] = (line[i] + paeth(left, up, corner)) & 255
        out.append(bytes(line))
        previous = line
    return width, height, bpp, out


def main():
    path = sys.argv[1]
    band = int(sys.argv[2]) if len(sys.argv) > 2 else 400
    width, height, bpp, lines = rows(path)
    coloured = []
    for top in range(0, height, band):
        count = 0
        for line in lines[top : top + band]:
            for x in range(0, width * bpp, bpp):
                r, g, b = line[x], line[x + 1], line[x + 2]
                if max(r, g, b) - min(r, g, b) > 60:
                    count += 1
        coloured.append(count)
    print(json.dumps({"width": width, "height": height, "band": band, "coloured": coloured}))


if __name__ == "__main__":
    main()
