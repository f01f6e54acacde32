"""The payload of every myoflow zenoh sample, format version 1 (docs/zenoh.md, "Topics and the wire
format"; the authoritative definition is engine/src/transport/zenoh/wire.rs)."""

import struct
from dataclasses import dataclass

import numpy as np

MAGIC = b"MYOF"
VERSION = 1
HEADER = struct.Struct("<4sBBBBIIQQQ")  # 40 bytes
SAMPLE, WATERMARK, END = 1, 2, 3
F64, BOOL = 1, 2


class WireError(ValueError):
    """A payload that is not a myoflow v1 frame (or not one this reader knows)."""


@dataclass(frozen=True)
class Frame:
    """One decoded payload: a sample (values set), a watermark or an end of stream."""

    kind: int
    stamp_ns: int
    seq: int
    sent_ns: int
    values: np.ndarray  # float64, or bool for a bool port; empty for a watermark or an end

    @property
    def is_sample(self):
        return self.kind == SAMPLE

    @property
    def is_end(self):
        return self.kind == END


def decode(payload):
    """Decodes one payload (bytes-like), checking magic, version, kind, element type and length."""
    p = bytes(payload)
    if len(p) < HEADER.size:
        raise WireError(f"a payload of {len(p)} bytes is shorter than the {HEADER.size}-byte header")
    magic, version, kind, elem, reserved, width, reserved2, stamp, seq, sent = HEADER.unpack_from(p)
    if magic != MAGIC:
        raise WireError(f"magic {magic!r} is not {MAGIC!r}: not a myoflow payload")
    if version != VERSION:
        raise WireError(f"format version {version}; this reader knows version {VERSION}")
    if kind not in (SAMPLE, WATERMARK, END):
        raise WireError(f"unknown frame kind {kind}")
    if elem not in (F64, BOOL):
        raise WireError(f"unknown element type {elem}")
    if reserved or reserved2:
        raise WireError("reserved header bytes are not zero")
    if kind != SAMPLE and width != 0:
        raise WireError(f"a watermark or end of stream with width {width}")
    if len(p) != HEADER.size + 8 * width:
        raise WireError(f"{len(p)} bytes for width {width}: expected {HEADER.size + 8 * width}")
    values = np.frombuffer(p, dtype="<f8", count=width, offset=HEADER.size)
    if elem == BOOL:
        values = values != 0.0
    return Frame(kind, stamp, seq, sent, values)
