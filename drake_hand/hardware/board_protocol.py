"""The serial protocol between the PC and the encoder/ToF/brake board (see docs/board_protocol.md).

Wire format: every frame is ``COBS(payload) + b"\\x00"``. The decoded payload is

    version:u8 | type:u8 | body | crc:u16 (little endian)

with the CRC-16/CCITT-FALSE (CRC-16/IBM-3740: poly 0x1021, init 0xFFFF, no reflection, xorout 0)
computed over ``version | type | body``. All multi-byte integers are little endian.

Orderings follow docs/architecture.md: encoders and brakes ``left_j0..2, right_j0..2`` (brake bit i
is joint i, 1 = engaged), ToF modules ``left_tof0..3, right_tof0..3``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import ClassVar, Union

from cobs import cobs
from crc import Calculator, Crc16

PROTOCOL_VERSION = 1
DELIMITER = b"\x00"
NUM_ENCODERS = 6
ENCODER_COUNTS_PER_REV = 4096  # the AEAT-8800 joint encoders are 12-bit absolute
NUM_TOF = 8
NUM_BRAKES = 6
#: Largest decoded payload accepted (version + type + body + CRC), bytes.
MAX_PAYLOAD = 64
#: Largest encoded frame accepted between two delimiters, bytes: COBS adds one byte per 254
#: (65 for a 64-byte payload; 66 with the delimiter).
MAX_ENCODED = MAX_PAYLOAD + -(-MAX_PAYLOAD // 254)
#: Largest ERROR text, bytes (64 - version, type, code, CRC).
MAX_ERROR_TEXT = MAX_PAYLOAD - 5
#: Largest raw encoder reading (12-bit) and VL6180X range status (4 bits).
MAX_ENCODER_COUNT = 4095
MAX_TOF_STATUS = 15

_CRC = Calculator(Crc16.IBM_3740, optimized=True)


def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (check value of b"123456789" is 0x29B1)."""
    return _CRC.checksum(bytes(data))


class MsgType:
    """Message type codes (the second payload byte)."""

    PING = 0x01
    PONG = 0x02
    STATE_REPORT = 0x10
    BRAKE_COMMAND = 0x20
    ERROR = 0x7F


@dataclass(frozen=True)
class Ping:
    """PC -> board: are you there? ``nonce`` is echoed in the Pong."""

    nonce: int = 0
    TYPE: ClassVar[int] = MsgType.PING
    FORMAT: ClassVar[str] = "<H"

    def body(self) -> bytes:
        return struct.pack(self.FORMAT, self.nonce)

    @classmethod
    def from_body(cls, body: bytes) -> "Ping":
        (nonce,) = struct.unpack(cls.FORMAT, body)
        return cls(nonce)


@dataclass(frozen=True)
class Pong:
    """Board -> PC reply to Ping: echoed nonce, the board's protocol version, firmware id."""

    nonce: int = 0
    protocol_version: int = PROTOCOL_VERSION
    firmware_id: int = 0
    TYPE: ClassVar[int] = MsgType.PONG
    FORMAT: ClassVar[str] = "<HBI"

    def body(self) -> bytes:
        return struct.pack(self.FORMAT, self.nonce, self.protocol_version, self.firmware_id)

    @classmethod
    def from_body(cls, body: bytes) -> "Pong":
        return cls(*struct.unpack(cls.FORMAT, body))


@dataclass(frozen=True)
class StateReport:
    """Board -> PC, periodic (30 Hz).

    seq: uint16 counter, +1 per report (wraps at 65536).
    encoder_counts: 6 raw 12-bit AEAT-8800 counts (0..4095).
    tof_range_mm: 8 VL6180X ranges, mm (255 = no target).
    tof_status: 8 VL6180X range status codes (register 0x04D bits 7:4).
    brake_mask: bit i = brake i engaged.
    fault_mask: bit i (0..5) = encoder i fault (SSI / magnet out of range); bit 6 = a ToF module
    failed to initialise; bit 7 = brake driver fault.
    """

    seq: int = 0
    encoder_counts: tuple[int, ...] = (0,) * NUM_ENCODERS
    tof_range_mm: tuple[int, ...] = (255,) * NUM_TOF
    tof_status: tuple[int, ...] = (0,) * NUM_TOF
    brake_mask: int = 0
    fault_mask: int = 0
    TYPE: ClassVar[int] = MsgType.STATE_REPORT
    FORMAT: ClassVar[str] = "<H6H8B8BBB"

    def body(self) -> bytes:
        return struct.pack(self.FORMAT, self.seq & 0xFFFF, *self.encoder_counts,
                           *self.tof_range_mm, *self.tof_status, self.brake_mask, self.fault_mask)

    @classmethod
    def from_body(cls, body: bytes) -> "StateReport":
        v = struct.unpack(cls.FORMAT, body)
        if max(v[1:7]) > MAX_ENCODER_COUNT:
            raise ValueError(f"encoder count {max(v[1:7])} > {MAX_ENCODER_COUNT}")
        if max(v[15:23]) > MAX_TOF_STATUS:
            raise ValueError(f"ToF range status {max(v[15:23])} > {MAX_TOF_STATUS}")
        return cls(v[0], tuple(v[1:7]), tuple(v[7:15]), tuple(v[15:23]), v[23], v[24])

    @property
    def brakes(self) -> tuple[int, ...]:
        """Brake states as 6 values 0/1."""
        return mask_to_bits(self.brake_mask, NUM_BRAKES)


@dataclass(frozen=True)
class BrakeCommand:
    """PC -> board: bit i of ``brake_mask`` = engage brake i. The board applies it immediately."""

    brake_mask: int = 0
    TYPE: ClassVar[int] = MsgType.BRAKE_COMMAND
    FORMAT: ClassVar[str] = "<B"

    def body(self) -> bytes:
        return struct.pack(self.FORMAT, self.brake_mask)

    @classmethod
    def from_body(cls, body: bytes) -> "BrakeCommand":
        (mask,) = struct.unpack(cls.FORMAT, body)
        if mask & 0xC0:
            raise ValueError(f"brake mask 0x{mask:02X}: bits 6 and 7 must be 0")
        return cls(mask)


@dataclass(frozen=True)
class Error:
    """Board -> PC: something went wrong on the board. ``code`` (see ErrorCode), ASCII text."""

    code: int = 0
    text: str = ""
    TYPE: ClassVar[int] = MsgType.ERROR

    def body(self) -> bytes:
        return struct.pack("<B", self.code) + self.text.encode("ascii", "replace")[:MAX_ERROR_TEXT]

    @classmethod
    def from_body(cls, body: bytes) -> "Error":
        if len(body) < 1:
            raise struct.error("ERROR body too short")
        if len(body) - 1 > MAX_ERROR_TEXT:
            raise ValueError(f"ERROR text of {len(body) - 1} bytes > {MAX_ERROR_TEXT}")
        if any(b >= 0x80 for b in body[1:]):
            raise ValueError("ERROR text is not ASCII")
        return cls(body[0], body[1:].decode("ascii"))


class ErrorCode:
    """Codes carried by Error messages."""

    BAD_FRAME = 1  # the board dropped a frame from the PC (CRC/COBS/length)
    UNKNOWN_TYPE = 2
    BAD_VERSION = 3
    HARDWARE = 4  # sensor or brake driver fault; text says which


Message = Union[Ping, Pong, StateReport, BrakeCommand, Error]
MESSAGE_CLASSES: dict[int, type] = {c.TYPE: c for c in (Ping, Pong, StateReport, BrakeCommand, Error)}


def bits_to_mask(bits) -> int:
    """Sequence of truthy values -> bitmask, element i -> bit i."""
    mask = 0
    for i, b in enumerate(bits):
        if b:
            mask |= 1 << i
    return mask


def mask_to_bits(mask: int, n: int) -> tuple[int, ...]:
    """Bitmask -> n values 0/1, bit i -> element i."""
    return tuple((mask >> i) & 1 for i in range(n))


def encode_payload(msg: Message, version: int = PROTOCOL_VERSION) -> bytes:
    """The decoded payload (version, type, body, CRC) of ``msg``."""
    head = bytes((version & 0xFF, msg.TYPE)) + msg.body()
    return head + struct.pack("<H", crc16(head))


def encode(msg: Message, version: int = PROTOCOL_VERSION) -> bytes:
    """The complete wire frame of ``msg``: COBS(payload) followed by the 0x00 delimiter."""
    return cobs.encode(encode_payload(msg, version)) + DELIMITER


def decode_payload(payload: bytes) -> Message:
    """Parse a decoded (un-COBSed) payload; raises FrameError (with ``.kind``) when invalid."""
    if len(payload) < 4:
        raise FrameError("short", f"payload of {len(payload)} bytes is shorter than 4")
    if len(payload) > MAX_PAYLOAD:
        raise FrameError("overlong", f"payload of {len(payload)} bytes is longer than "
                                     f"{MAX_PAYLOAD}")
    head, (crc,) = payload[:-2], struct.unpack("<H", payload[-2:])
    if crc16(head) != crc:
        raise FrameError("crc", f"CRC 0x{crc:04X} != computed 0x{crc16(head):04X}")
    version, mtype = head[0], head[1]
    if version != PROTOCOL_VERSION:
        raise FrameError("version", f"protocol version {version} != {PROTOCOL_VERSION}")
    cls = MESSAGE_CLASSES.get(mtype)
    if cls is None:
        raise FrameError("unknown_type", f"unknown message type 0x{mtype:02X}")
    try:
        return cls.from_body(bytes(head[2:]))
    except (struct.error, ValueError) as e:
        raise FrameError("length", f"bad body for type 0x{mtype:02X}: {e}") from None


class FrameError(ValueError):
    """An invalid frame; ``kind`` is one of cobs, short, crc, version, unknown_type, length,
    overlong."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


@dataclass
class FrameDecoder:
    """Incremental decoder: ``feed(bytes) -> list[Message]``.

    Bytes are buffered until a 0x00 delimiter; each delimited chunk is COBS-decoded, checked and
    parsed. Invalid chunks are dropped and counted by kind; decoding always resumes at the byte
    after the next delimiter. Empty chunks (consecutive delimiters) are ignored without counting.
    A chunk that grows past MAX_ENCODED bytes without a delimiter is dropped (``overlong``) and the
    rest up to the next delimiter discarded. ``feed`` never raises on any input.
    """

    max_encoded: int = MAX_ENCODED
    frames_ok: int = 0
    cobs_errors: int = 0
    short_errors: int = 0
    crc_errors: int = 0
    version_errors: int = 0
    unknown_type_errors: int = 0
    length_errors: int = 0
    overlong_errors: int = 0
    _buf: bytearray = field(default_factory=bytearray, repr=False)
    _discarding: bool = field(default=False, repr=False)

    @property
    def frames_dropped(self) -> int:
        """Total frames dropped for any reason."""
        return (self.cobs_errors + self.short_errors + self.crc_errors + self.version_errors
                + self.unknown_type_errors + self.length_errors + self.overlong_errors)

    def reset(self) -> None:
        """Forget buffered bytes (e.g. after reopening the port); counters are kept."""
        self._buf.clear()
        self._discarding = False

    def feed(self, data: bytes) -> list[Message]:
        """Consume ``data`` and return the messages completed by it, in order."""
        out: list[Message] = []
        start = 0
        data = bytes(data)
        while start <= len(data):
            end = data.find(0, start)
            if end < 0:
                self._append(data[start:])
                break
            self._append(data[start:end])
            chunk, discarding = bytes(self._buf), self._discarding
            self.reset()
            start = end + 1
            if discarding or not chunk:
                continue
            msg = self._decode_chunk(chunk)
            if msg is not None:
                out.append(msg)
        return out

    def _append(self, part: bytes) -> None:
        if self._discarding:
            return
        self._buf += part
        if len(self._buf) > self.max_encoded:
            self.overlong_errors += 1
            self._buf.clear()
            self._discarding = True

    def _decode_chunk(self, chunk: bytes) -> Message | None:
        try:
            payload = cobs.decode(chunk)
        except cobs.DecodeError:
            self.cobs_errors += 1
            return None
        try:
            msg = decode_payload(payload)
        except FrameError as e:
            name = f"{e.kind}_errors"
            setattr(self, name, getattr(self, name) + 1)
            return None
        self.frames_ok += 1
        return msg
