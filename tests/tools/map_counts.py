#!/usr/bin/env python3
"""Independent cell counts of map_server and Moving AI maps, from the map_server formulas.

Standard library only (own PGM and PNG decoding), so it shares no code with the Rust loaders.
Usage: map_counts.py MAP [MAP ...]   -> one JSON object per map on stdout.
With --check BINARY it also runs `BINARY map-info --json` and fails on any difference.
"""
import json
import os
import re
import struct
import subprocess
import sys
import zlib


def read_pgm(data):
    tokens, pos = [], 2
    while len(tokens) < 3:
        m = re.compile(rb"\s*(#[^\n]*\n\s*)*(\d+)").match(data, pos)
        tokens.append(int(m.group(2)))
        pos = m.end()
    w, h, maxval = tokens
    if data[:2] == b"P2":
        vals = [int(t) for t in data[pos:].split()[: w * h]]
    else:
        raster = data[pos + 1:]
        if maxval > 255:
            vals = list(struct.unpack(">%dH" % (w * h), raster[: 2 * w * h]))
        else:
            vals = list(raster[: w * h])
    return w, h, [[v / maxval] for v in vals], 1, False


def read_png(data):
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    w, h, depth, ctype, _, _, interlace = ihdr
    assert depth == 8 and interlace == 0 and ctype in (0, 2, 4, 6), "only 8-bit non-palette PNGs"
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * channels
    rows, prev, i = [], bytearray(stride), 0
    for _ in range(h):
        f = raw[i]
        line = bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - channels] if x >= channels else 0
            b = prev[x]
            c = prev[x - channels] if x >= channels else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[x] = (line[x] + pred) & 255
        rows.append(line)
        prev = line
    pixels = [[v / 255 for v in row[x * channels:(x + 1) * channels]] for row in rows for x in range(w)]
    colour = 1 if ctype in (0, 4) else 3
    return w, h, pixels, colour, ctype in (4, 6)


def parse_yaml(text):
    out = {}
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if ":" in line:
            k, v = line.split(":", 1)
            out[k.strip()] = v.strip()
    return out


def map_server_counts(path, occupied_threshold=65):
    y = parse_yaml(open(path).read())
    image = os.path.join(os.path.dirname(path), y["image"])
    data = open(image, "rb").read()
    w, h, pixels, colour, alpha = read_png(data) if data.startswith(b"\x89PNG") else read_pgm(data)
    mode = y.get("mode", "trinary")
    negate = y.get("negate", "0") in ("1", "true")
    occ_t, free_t = float(y["occupied_thresh"]), float(y["free_thresh"])
    counts = {"free": 0, "occupied": 0, "unknown": 0}
    for px in pixels:
        chans = [px[0]] * 3 if colour == 1 else px[:3]
        if mode == "trinary" and alpha:
            chans = chans + [px[-1]]
        shade = sum(chans) / len(chans)
        occ = shade if negate else 1 - shade
        if mode == "trinary":
            v = 100 if occ > occ_t else (0 if occ < free_t else -1)
        elif mode == "scale":
            if alpha and px[-1] < 1:
                v = -1
            elif occ > occ_t:
                v = 100
            elif occ < free_t:
                v = 0
            else:
                v = round((occ - free_t) / (occ_t - free_t) * 100)
        else:
            r = round(shade * 255)
            v = r if 0 <= r <= 100 else -1
        if v == -1:
            counts["unknown"] += 1
        elif v == 0:
            counts["free"] += 1
        if v >= occupied_threshold:
            counts["occupied"] += 1
    return {"width": w, "height": h, **counts}


def moving_ai_counts(path):
    lines = open(path).read().splitlines()
    h = int(lines[1].split()[1])
    w = int(lines[2].split()[1])
    grid = "".join(lines[4:4 + h])
    free = sum(grid.count(c) for c in ".GS")
    occupied = sum(grid.count(c) for c in "@OTW")
    return {"width": w, "height": h, "free": free, "occupied": occupied, "unknown": 0}


def counts(path):
    return moving_ai_counts(path) if path.endswith(".map") else map_server_counts(path)


def main(argv):
    binary = None
    if argv and argv[0] == "--check":
        binary, argv = argv[1], argv[2:]
    failed = 0
    for path in argv:
        expected = counts(path)
        print(json.dumps({"map": path, **expected}))
        if binary:
            got = json.loads(subprocess.run([binary, "map-info", "--map", path, "--json"],
                                            capture_output=True, check=True, text=True).stdout)
            diff = {k: (v, got.get(k)) for k, v in expected.items() if got.get(k) != v}
            if diff:
                failed += 1
                print(f"MISMATCH {path}: (python, rust) {diff}")
    if binary:
        print(f"map counts: {len(argv) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
