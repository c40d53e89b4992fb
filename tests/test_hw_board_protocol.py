"""Board serial protocol: framing, CRC, resynchronisation, incremental decoding."""

import struct

import pytest
from cobs import cobs
from hypothesis import given, settings
from hypothesis import strategies as st

from drake_hand.hardware import board_protocol as bp

REPORT = bp.StateReport(seq=65535, encoder_counts=(0, 1, 2048, 4095, 17, 0),
                        tof_range_mm=(0, 255, 10, 20, 30, 40, 50, 0),
                        tof_status=(0, 7, 0, 0, 11, 0, 0, 15), brake_mask=0b101011, fault_mask=0)
ALL = [bp.Ping(1234), bp.Pong(1234, bp.PROTOCOL_VERSION, 0xDEADBEEF), REPORT,
       bp.BrakeCommand(0b111111), bp.Error(bp.ErrorCode.HARDWARE, "tof 3 init")]


def test_crc_check_value():
    assert bp.crc16(b"123456789") == 0x29B1


@pytest.mark.parametrize("msg", ALL)
def test_round_trip(msg):
    frame = bp.encode(msg)
    assert frame.endswith(b"\x00") and frame.count(0) == 1
    dec = bp.FrameDecoder()
    assert dec.feed(frame) == [msg]
    assert dec.frames_ok == 1 and dec.frames_dropped == 0


def test_state_report_layout():
    payload = bp.encode_payload(REPORT)
    assert payload[0] == bp.PROTOCOL_VERSION and payload[1] == 0x10
    assert len(payload) == 2 + 32 + 2
    assert struct.unpack("<H", payload[2:4])[0] == 65535
    assert REPORT.brakes == (1, 1, 0, 1, 0, 1)
    assert bp.bits_to_mask(REPORT.brakes) == REPORT.brake_mask


def test_crc_failure_dropped_and_counted():
    payload = bytearray(bp.encode_payload(REPORT))
    payload[5] ^= 0x01
    dec = bp.FrameDecoder()
    assert dec.feed(cobs.encode(bytes(payload)) + b"\x00" + bp.encode(bp.Ping(7))) == [bp.Ping(7)]
    assert dec.crc_errors == 1 and dec.frames_dropped == 1


def test_version_unknown_type_and_length_errors():
    dec = bp.FrameDecoder()
    bad_version = bp.encode(bp.Ping(1), version=9)
    head = bytes((bp.PROTOCOL_VERSION, 0x55))
    unknown = cobs.encode(head + struct.pack("<H", bp.crc16(head))) + b"\x00"
    head = bytes((bp.PROTOCOL_VERSION, bp.MsgType.STATE_REPORT, 1, 2, 3))
    short_body = cobs.encode(head + struct.pack("<H", bp.crc16(head))) + b"\x00"
    assert dec.feed(bad_version + unknown + short_body + b"\x01\x00") == []
    assert (dec.version_errors, dec.unknown_type_errors, dec.length_errors, dec.short_errors) == \
        (1, 1, 1, 1)
    assert dec.frames_dropped == 4


def test_garbage_resync():
    dec = bp.FrameDecoder()
    stream = b"\x13\x37\xff\xfe" + bp.encode(REPORT)  # garbage glued to the front of a frame
    stream += b"\x00\x00" + bp.encode(REPORT) + b"\x05\x05\x05\x00" + bp.encode(bp.Ping(3))
    out = dec.feed(stream)
    assert out == [REPORT, bp.Ping(3)]
    assert dec.frames_dropped == 2


def test_truncated_frame_then_good():
    dec = bp.FrameDecoder()
    frame = bp.encode(REPORT)
    assert dec.feed(frame[:10] + b"\x00" + frame) == [REPORT]
    assert dec.frames_dropped == 1


def test_overlong_dropped():
    dec = bp.FrameDecoder()
    assert dec.feed(b"\x07" * 500) == []
    assert dec.overlong_errors == 1
    assert dec.feed(b"\x07" * 500 + b"\x00" + bp.encode(bp.Ping(1))) == [bp.Ping(1)]
    assert dec.overlong_errors == 1


@pytest.mark.parametrize("chunk", [1, 2, 3, 7, 50])
def test_partial_frames_across_reads(chunk):
    stream = b"".join(bp.encode(m) for m in ALL) * 3
    dec = bp.FrameDecoder()
    out = []
    for i in range(0, len(stream), chunk):
        out += dec.feed(stream[i:i + chunk])
    assert out == ALL * 3 and dec.frames_dropped == 0


@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(max_size=80), max_size=8))
def test_random_streams_never_raise_never_yield_bad_crc(chunks):
    dec = bp.FrameDecoder()
    out = []
    for c in chunks:
        out += dec.feed(c)
    for msg in out:  # every yielded message passed its CRC: its payload verifies
        payload = bp.encode_payload(msg)
        assert bp.crc16(payload[:-2]) == struct.unpack("<H", payload[-2:])[0]
    stream = b"".join(chunks)
    assert dec.frames_ok == len(out)
    assert dec.frames_ok + dec.frames_dropped <= stream.count(0) + 1


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.binary(max_size=40), st.sampled_from(ALL)), max_size=6))
def test_frames_after_delimiter_survive_garbage(pairs):
    stream = b"".join(g + b"\x00" + bp.encode(m) for g, m in pairs)
    assert bp.FrameDecoder().feed(stream) == [m for _, m in pairs]


# --- every limit of docs/board_protocol.md (issue 13) -------------------------------------------
def _frame(mtype, body):
    head = bytes((bp.PROTOCOL_VERSION, mtype)) + bytes(body)
    payload = head + struct.pack("<H", bp.crc16(head))
    return payload, cobs.encode(payload) + b"\x00"


def test_error_frame_at_the_payload_limit_accepted_one_over_dropped():
    ok_payload, ok = _frame(bp.MsgType.ERROR, b"\x04" + b"x" * 59)  # 64-byte payload
    over_payload, over = _frame(bp.MsgType.ERROR, b"\x04" + b"x" * 60)  # 65 bytes
    assert len(ok_payload) == bp.MAX_PAYLOAD and len(over_payload) == bp.MAX_PAYLOAD + 1
    dec = bp.FrameDecoder()
    assert dec.feed(ok + over + bp.encode(bp.Ping(3))) == [bp.Error(4, "x" * 59), bp.Ping(3)]
    assert dec.frames_dropped == 1
    with pytest.raises(bp.FrameError) as e:
        bp.decode_payload(over_payload)
    assert e.value.kind == "overlong"


@pytest.mark.parametrize("mtype,body", [
    (bp.MsgType.ERROR, b"\x04tof \xff init"),  # text not ASCII
    (bp.MsgType.BRAKE_COMMAND, b"\x40"),  # bit 6 must be 0
    (bp.MsgType.BRAKE_COMMAND, b"\x80"),  # bit 7 must be 0
    (bp.MsgType.STATE_REPORT, bp.StateReport(encoder_counts=(4096, 0, 0, 0, 0, 0)).body()),
    (bp.MsgType.PONG, bp.Pong(1).body() + b"\x00"),  # one byte too long
])
def test_out_of_range_fields_dropped(mtype, body):
    _, frame = _frame(mtype, body)
    dec = bp.FrameDecoder()
    assert dec.feed(frame + bp.encode(bp.Ping(9))) == [bp.Ping(9)]
    assert dec.frames_dropped == 1


def test_longest_valid_frame_plus_one_byte_without_delimiter_dropped():
    _, ok = _frame(bp.MsgType.ERROR, b"\x04" + b"x" * 59)
    assert len(ok) - 1 == bp.MAX_ENCODED  # the longest encoded frame fits exactly
    dec = bp.FrameDecoder()
    assert dec.feed(b"\x01" * (bp.MAX_ENCODED + 1) + b"\x00" + ok) == [bp.Error(4, "x" * 59)]
    assert dec.overlong_errors == 1
