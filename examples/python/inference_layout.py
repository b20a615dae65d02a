"""The inference layout of disc/io/datasets/inference.hpp, written with the standard library only.

export_inference.py writes both its real and its fake frames through write_frame, so the test of
the fake mode checks the very code that writes the real one.
"""

import array
import os
import struct
import sys
import zlib



class Array:
    """An n-d array as NPY stores it: a shape, a little-endian dtype ('<f4', '<f2') and bytes."""

    def __init__(self, shape, descr, data):
        count = 1
        for d in shape:
            count *= d
        size = {"<f4": 4, "<f2": 2}[descr]
        if len(data) != count * size:
            raise ValueError("%d bytes for shape %s of %s" % (len(data), shape, descr))
        self.shape, self.descr, self.data = tuple(shape), descr, bytes(data)


def float32_array(shape, values):
    """An Array of float32 from Python numbers."""
    a = array.array("f", values)
    if sys.byteorder == "big":
        a.byteswap()
    return Array(shape, "<f4", a.tobytes())


def numpy_array(a, half=False):
    """An Array from a numpy array (real mode)."""
    import numpy as np

    descr = "<f2" if half else "<f4"
    return Array(a.shape, descr, np.ascontiguousarray(a, dtype=np.dtype(descr)).tobytes())


def _write_atomically(path, payload):
    # Like disc's writers: a partial file never replaces a complete one.
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(payload)
    os.replace(tmp, path)


def write_npy(path, arr):
    """NPY version 1.0, C order; the header is padded so the data starts at a multiple of 64."""
    dims = ", ".join(str(d) for d in arr.shape)
    shape = "(%s,)" % dims if len(arr.shape) == 1 else "(%s)" % dims
    header = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (arr.descr, shape)
    pad = 64 - (10 + len(header) + 1) % 64
    header = (header + " " * (pad % 64) + "\n").encode("latin1")
    _write_atomically(path, b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header +
                      arr.data)


def _png_chunk(kind, data):
    body = kind + data
    return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)


def write_png16(path, width, height, samples):
    """A 16-bit greyscale PNG; `samples` holds H * W big-endian uint16 values, row-major."""
    if len(samples) != 2 * width * height:
        raise ValueError("%d bytes for a %d x %d 16-bit image" % (len(samples), width, height))
    stride = 2 * width
    raw = b"".join(b"\x00" + samples[r * stride:(r + 1) * stride] for r in range(height))
    ihdr = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    _write_atomically(path, b"\x89PNG\r\n\x1a\n" + _png_chunk(b"IHDR", ihdr) +
                      _png_chunk(b"IDAT", zlib.compress(raw, 6)) + _png_chunk(b"IEND", b""))


def frame_dir(out, frame_id):
    return os.path.join(out, "frame_%06d" % frame_id)


def write_frame(out, frame_id, width, height, labels, confidences, dino, clip, clip_global):
    """One frame's files. `labels`: H * W big-endian uint16 bytes with values in [0, N];
    confidences: Array [N]; dino, clip: Arrays [h, w, C]; clip_global: Array [C]."""
    n = confidences.shape[0]
    if len(confidences.shape) != 1 or n > 65535:
        raise ValueError("confidences must be [N] with N <= 65535")
    if len(dino.shape) != 3 or len(clip.shape) != 3 or clip_global.shape != (clip.shape[2],):
        raise ValueError("dino and clip are [h, w, C], clip_global [C] of clip's C")
    d = frame_dir(out, frame_id)
    os.makedirs(d, exist_ok=True)
    write_png16(os.path.join(d, "masks.png"), width, height, labels)
    write_npy(os.path.join(d, "confidences.npy"), confidences)
    write_npy(os.path.join(d, "dino.npy"), dino)
    write_npy(os.path.join(d, "clip.npy"), clip)
    write_npy(os.path.join(d, "clip_global.npy"), clip_global)
