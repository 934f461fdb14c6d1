#!/usr/bin/env python3
"""Checks a screenshot of the simx view against what the server says.

Usage: view-check-screenshot.py SHOT.png BASE_URL WIDTH HEIGHT

Reads /scene.json and /frame.json from BASE_URL, maps world metres to
pixels by the page's rule (view/static/view.js: bounds fitted with a 20 px
margin, centred, y up) and checks: the robot's colour at its centre, most
laser hit pixels next to a wall's pixels, and the map showing both unknown
and free cells. Only the standard library: PNG decoded with zlib.
"""
import json
import struct
import sys
import urllib.request
import zlib

import check_report

ROBOT = (255, 140, 0)
HIT = (255, 0, 0)
OBSTACLES = ((110, 110, 110), (160, 120, 74), (90, 143, 191))  # wall, box, cylinder
UNKNOWN = (200, 200, 200)
FREE = (255, 255, 255)


def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def read_png(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat = 8, b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), f"unsupported PNG: depth {depth}, colour {colour}"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    bpp = 3 if colour == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], (prev[i - bpp] if i >= bpp else 0)
            line[i] = (line[i] + (0, a, b, (a + b) // 2, paeth(a, b, c))[f]) & 255
        rows.append([tuple(line[x * bpp:x * bpp + 3]) for x in range(w)])
        prev = line
    return w, h, rows


def near(c, ref, tol=12):
    return all(abs(a - b) <= tol for a, b in zip(c, ref))


def main():
    shot, base, width, height = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    scene = json.load(urllib.request.urlopen(base + "/scene.json"))
    frame = json.load(urllib.request.urlopen(base + "/frame.json"))
    w, h, px = read_png(shot)
    assert (w, h) == (width, height), f"screenshot is {w}x{h}"
    (x0, y0), (x1, y1) = scene["min"], scene["max"]
    scale = min((w - 40) / (x1 - x0), (h - 40) / (y1 - y0))
    to_px = lambda x, y: (round(w / 2 + (x - (x0 + x1) / 2) * scale), round(h / 2 - (y - (y0 + y1) / 2) * scale))
    failures = []
    robot = frame["robots"][0]
    rx, ry = to_px(robot["x"], robot["y"])
    if not near(px[ry][rx], ROBOT):
        failures.append(f"robot centre pixel ({rx}, {ry}) is {px[ry][rx]}, not orange")
    hits = [(x, y) for y in range(h) for x in range(w) if near(px[y][x], HIT, 30)]
    by_wall = [p for p in hits if any(any(near(px[yy][xx], o, 8) for o in OBSTACLES)
               for yy in range(max(0, p[1] - 4), min(h, p[1] + 5)) for xx in range(max(0, p[0] - 4), min(w, p[0] + 5)))]
    expected_hits = len(robot["scan"]["hits"])
    if len(hits) < expected_hits or len(by_wall) < 0.8 * len(hits):
        failures.append(f"{len(hits)} hit pixels ({expected_hits} hits sent), {len(by_wall)} next to an obstacle")
    unknown = sum(near(c, UNKNOWN, 3) for row in px for c in row)
    free = sum(near(c, FREE, 0) for row in px for c in row)
    if unknown < 1000 or free < 1000:
        failures.append(f"map not partly filled: {unknown} unknown, {free} free pixels")
    print(f"view screenshot: robot at ({rx}, {ry}) {px[ry][rx]}, {len(hits)} hit pixels ({len(by_wall)} by walls), "
          f"{unknown} unknown and {free} free map pixels")
    check_report.finish("view-screenshot", failures, checks=3)


if __name__ == "__main__":
    main()
