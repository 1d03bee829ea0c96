#!/usr/bin/python3
"""Writes the binary frame-record seeds of the frame-level fuzz targets (frame_decoder, rft,
sdo_server; record format in fuzz_support.hpp FrameRecords) from candump logs.

Usage: tests/fuzz/make_frame_seeds.py OUT_FILE [--selector N] LOG...
One record per frame of the logs, in order; the selector (bits 6..7 of each record's flags
byte, default 0) is the target's own: interface, sensor id or clock step.
"""
import struct
import sys


def records(path, selector):
    out = bytearray()
    for line in open(path):
        line = line.strip()
        if not line.startswith("("):
            continue
        frame = line.split()[2]
        ident, data = frame.split("#", 1)
        flags = selector << 6
        value = int(ident, 16)
        if len(ident) == 8:
            if value & 0x20000000:
                flags |= 0x08
                value &= 0x1FFFFFFF
            else:
                flags |= 0x01
        if data.startswith("#"):
            flags |= 0x04 | ((int(data[1], 16) & 0x3) << 4)
            data = data[2:]
        if data[:1] in ("R", "r"):
            flags |= 0x02
            length = int(data[1:] or "0", 16)
            payload = b""
        else:
            payload = bytes.fromhex(data.split("_")[0].replace(".", ""))
            length = len(payload)
        out += struct.pack("<BIB", flags, value, length) + payload
    return out


def main(argv):
    out, rest = argv[1], argv[2:]
    selector = 0
    if rest[:1] == ["--selector"]:
        selector, rest = int(rest[1]), rest[2:]
    blob = bytearray()
    for log in rest:
        blob += records(log, selector)
    open(out, "wb").write(blob)


if __name__ == "__main__":
    main(sys.argv)
