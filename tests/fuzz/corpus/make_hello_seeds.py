#!/usr/bin/env python3
"""Writes tests/fuzz/corpus/hello/: protocol v2 hellos (docs/wire-protocol.md) for hello_fuzzer.

    python3 tests/fuzz/corpus/make_hello_seeds.py

Valid hellos (plain, left mirrored and smoothed, right with timestamps, each followed by a frame
so the fuzzer sees trailing bytes), a server hello reply, and one bad hello per refused field.
"""
import os
import struct

HELLO_MAGIC = bytes([0x48, 0x52, 0xFF, 0xFF]) + b"glov"
SERVER_MAGIC = bytes([0x48, 0x52, 0xFF, 0xFF]) + b"serv"


def hello(flags=0, side=0, rig=0, reserved=0, min_cutoff=0.0, beta=0.0, version=2):
    return HELLO_MAGIC + struct.pack("<HHBBHdd", version, flags, side, rig, reserved, min_cutoff, beta)


def frame(*inputs):
    return struct.pack("<4f", *inputs)


SEEDS = {
    "plain": hello() + frame(0.25, 0.5, 0.75, 0.125),
    "left_mirror_smooth": hello(flags=3, side=1, min_cutoff=4.0, beta=3.0) + frame(0, 0, 0, 0),
    "right_timestamps": hello(flags=4, side=2) + struct.pack("<d", 12.5) + frame(1, 1, 1, 1),
    "all_flags": hello(flags=7, side=1, min_cutoff=1.0, beta=0.5),
    "bad_version": hello(version=3),
    "bad_flags": hello(flags=0x0100),
    "bad_rig": hello(rig=1),
    "bad_smooth": hello(flags=2, min_cutoff=0.0, beta=1.0),
    "truncated": hello()[:20],
    "server_hello": SERVER_MAGIC + struct.pack("<HBBHHBBHdd", 2, 0, 0, 45, 3, 1, 0, 4, 4.0, 3.0) + b"fcnn",
}

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "hello")
os.makedirs(out, exist_ok=True)
for name, data in SEEDS.items():
    with open(os.path.join(out, name), "wb") as f:
        f.write(data)
