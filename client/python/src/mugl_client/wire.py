"""Decoding a serialized mugl.v1.Motion into numpy arrays without a Python
loop over its floats.

The message's scalar fields are parsed by protobuf; its packed float arrays
(joints, trajectory, rotations) are located in the serialized bytes by a scan
of the top-level fields and read with numpy.frombuffer, which is about 25
times faster than converting protobuf's repeated field (np.fromiter). If the
arrays are not packed (legal protobuf, though the server always packs), it
falls back to the repeated fields. Pure functions; thread-safe.
"""
from __future__ import annotations

import numpy as np

from ._proto import motion_pb2

_LENGTH_DELIMITED = 2
_ARRAY_FIELDS = (8, 9, 10)  # joints, trajectory, rotations


def _varint(data: bytes, pos: int) -> tuple[int, int]:
    result = 0
    shift = 0
    while True:
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if byte < 0x80:
            return result, pos
        shift += 7
        if shift > 63:
            raise ValueError("varint longer than 10 bytes")


def packed_float_spans(data: bytes) -> dict[int, tuple[int, int]] | None:
    """{field number: (byte offset, float count)} of the packed float fields
    8, 9 and 10 of a serialized Motion, or None if one of them is not a
    single packed run (then read the parsed message's repeated fields)."""
    spans: dict[int, tuple[int, int]] = {}
    pos, end = 0, len(data)
    while pos < end:
        key, pos = _varint(data, pos)
        number, wire_type = key >> 3, key & 7
        if wire_type == 0:
            _, pos = _varint(data, pos)
        elif wire_type == 1:
            pos += 8
        elif wire_type == 5:
            if number in _ARRAY_FIELDS:
                return None  # unpacked floats
            pos += 4
        elif wire_type == _LENGTH_DELIMITED:
            size, pos = _varint(data, pos)
            if number in _ARRAY_FIELDS:
                if number in spans or size % 4:
                    return None  # split runs: let protobuf merge them
                spans[number] = (pos, size // 4)
            pos += size
        else:
            raise ValueError(f"wire type {wire_type} in a Motion")
    if pos != end:
        raise ValueError("truncated Motion")
    return spans


def float_arrays(data: bytes, message: motion_pb2.Motion
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The joints, trajectory and rotations of `message` (parsed from `data`)
    as flat writable float32 arrays (rotations may be empty)."""
    spans = packed_float_spans(data)
    fields = (message.joints, message.trajectory, message.rotations)
    out = []
    for number, field in zip(_ARRAY_FIELDS, fields):
        if spans is None:
            out.append(np.fromiter(field, dtype=np.float32, count=len(field)))
            continue
        offset, count = spans.get(number, (0, 0))
        if count != len(field):
            raise ValueError(f"field {number}: {count} packed floats, "
                             f"{len(field)} parsed")
        out.append(np.frombuffer(data, dtype="<f4", count=count,
                                 offset=offset).astype(np.float32, copy=True))
    return out[0], out[1], out[2]
