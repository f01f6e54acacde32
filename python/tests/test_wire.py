"""The wire format's documented bytes (the same payload as engine/src/transport/zenoh/wire.rs's
`a_sample_has_the_documented_bytes`) decode to what was encoded; malformed payloads are refused."""

import struct

import numpy as np
import pytest

from myoflow import WireError, decode

SAMPLE = (b"MYOF" + bytes([1, 1, 1, 0]) + struct.pack("<I", 2) + bytes(4)
          + struct.pack("<QQQ", 2_500_000, 7, 1_700_000_000_000_000_000)
          + struct.pack("<2d", 1.5, -0.25))


def test_a_documented_sample_decodes_to_its_stamp_sequence_and_values():
    f = decode(SAMPLE)
    assert f.is_sample
    assert (f.stamp_ns, f.seq, f.sent_ns) == (2_500_000, 7, 1_700_000_000_000_000_000)
    assert f.values.dtype == np.float64
    assert f.values.tolist() == [1.5, -0.25]


def test_a_bool_sample_decodes_to_a_bool_array():
    p = bytearray(SAMPLE)
    p[6] = 2
    p[40:] = struct.pack("<2d", 1.0, 0.0)
    assert decode(bytes(p)).values.tolist() == [True, False]


def test_a_watermark_and_an_end_carry_no_values():
    mark = b"MYOF" + bytes([1, 2, 1, 0]) + bytes(8) + struct.pack("<QQQ", 10, 8, 3)
    f = decode(mark)
    assert (f.is_sample, f.is_end, f.stamp_ns, f.seq, len(f.values)) == (False, False, 10, 8, 0)
    end = bytearray(mark)
    end[5] = 3
    assert decode(bytes(end)).is_end


@pytest.mark.parametrize("at, byte, reason", [
    (0, ord("X"), "magic"),
    (4, 2, "format version 2"),
    (5, 9, "unknown frame kind 9"),
    (6, 7, "unknown element type 7"),
    (7, 1, "reserved"),
])
def test_every_malformed_header_is_refused_with_its_reason(at, byte, reason):
    p = bytearray(SAMPLE)
    p[at] = byte
    with pytest.raises(WireError, match=reason):
        decode(bytes(p))


def test_a_payload_of_the_wrong_length_is_refused():
    with pytest.raises(WireError, match="shorter than the 40-byte header"):
        decode(SAMPLE[:39])
    with pytest.raises(WireError, match="48 bytes for width 2: expected 56"):
        decode(SAMPLE[:-8])
