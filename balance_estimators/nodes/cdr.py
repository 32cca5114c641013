"""CDR codecs for the estimator node's 1 kHz path: its three inputs decoded, its outputs encoded.

rclpy hands a ``raw=True`` subscription the serialized message (``bytes``) and publishes
``bytes`` as an already serialized message, so the node never builds rosidl message objects
on its hot path (building and converting them cost ≈ 80 µs per input triple and ≈ 100 µs per
estimate here). The layout is plain CDR (XCDR1, little-endian, the encoding Fast DDS uses for
ROS 2 types): a 4-byte encapsulation header, then the fields in ``.msg`` order, each primitive
aligned to its size counted from the end of that header, strings as ``uint32`` length
(including the terminating NUL) + bytes, sequences as ``uint32`` count + elements.

Decoders raise :class:`CdrError` on anything they cannot read (truncated or malformed bytes,
another encapsulation); :func:`decode_joint_state` & co. never return partial data. The
encapsulation check is strict: a message in another CDR flavour (big-endian, XCDR2) raises
CdrError with ``unsupported=True`` so a caller can fall back to rclpy's deserializer.
Round trips against rclpy's ``serialize_message`` / ``deserialize_message`` are tested in
``test/nodes/test_cdr.py``. No rclpy import here (the tests bring it).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import StateError

if TYPE_CHECKING:
    from balance_estimators.suite import BalanceEstimateResult

__all__ = [
    "BalanceEstimateEncoder",
    "CdrError",
    "FootContactData",
    "FootContactsData",
    "JointStateData",
    "JointStateDecoder",
    "OdometryData",
    "decode_foot_contacts",
    "decode_odometry",
    "encode_point_stamped",
]

FloatArray = NDArray[np.float64]
ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE, no options
_HDR = 4  # alignment is counted from the end of the encapsulation header
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_DOUBLES9 = struct.Struct("<9d")
_WORLD = "world"


class CdrError(StateError):
    """Serialized bytes that are not the expected message (truncated, malformed, other CDR).

    ``unsupported`` is True when only the encapsulation (e.g. big-endian CDR) is unknown:
    the bytes may be a valid message that rclpy's own deserializer reads.
    """

    def __init__(self, message: str, unsupported: bool = False) -> None:
        super().__init__(message)
        self.unsupported = unsupported


class JointStateData(NamedTuple):
    """sensor_msgs/JointState as the node uses it: stamp (ns), names, positions, velocities.

    ``velocity`` is None when the message has none (the library then takes zeros); efforts are
    read (the message must be complete) but not kept.
    """

    stamp: int
    names: tuple[str, ...]
    position: FloatArray
    velocity: FloatArray | None


class OdometryData(NamedTuple):
    """nav_msgs/Odometry: stamp (ns), pose (x, y, z, qx, qy, qz, qw) in the world frame and the
    twist (vx, vy, vz, wx, wy, wz) in the child frame (REP 105)."""

    stamp: int
    pose: FloatArray
    twist: FloatArray


class FootContactData(NamedTuple):
    """One balance_msgs/FootContact: name, contact flag, wrench (fx, fy, fz, tx, ty, tz), COP."""

    name: str
    in_contact: bool
    wrench: tuple[float, ...]
    cop: tuple[float, float, float]


class FootContactsData(NamedTuple):
    """balance_msgs/FootContacts: stamp (ns) and the feet."""

    stamp: int
    feet: tuple[FootContactData, ...]


def _pad(off: int, align: int) -> int:
    """``off`` (absolute) moved up to a multiple of ``align`` counted from the CDR header."""
    return off + (-(off - _HDR)) % align


def _check_header(buf: bytes, what: str) -> None:
    if len(buf) < 12:
        raise CdrError(f"{what}: {len(buf)} bytes, shorter than a CDR header and a stamp")
    if buf[:2] != ENCAPSULATION[:2]:
        raise CdrError(
            f"{what}: encapsulation {buf[:2].hex()} is not CDR little-endian (0001)",
            unsupported=True,
        )


def _stamp_ns(buf: bytes) -> int:
    sec, nsec = _STAMP.unpack_from(buf, _HDR)
    return int(sec) * 1_000_000_000 + int(nsec)


def _string(buf: bytes, off: int, what: str) -> tuple[str, int]:
    """(text, offset after it) of the CDR string at ``off`` (aligned here)."""
    off = _pad(off, 4)
    try:
        (n,) = _U32.unpack_from(buf, off)
    except struct.error:
        raise CdrError(f"{what}: truncated at byte {off} (string length)") from None
    end = off + 4 + n
    if n == 0 or end > len(buf) or buf[end - 1] != 0:
        raise CdrError(f"{what}: malformed string at byte {off} (length {n}, {len(buf)} bytes)")
    text = buf[off + 4 : end - 1]
    if 0 in text:
        raise CdrError(f"{what}: string at byte {off} has a NUL before its end")
    try:
        return text.decode(), end
    except UnicodeDecodeError:
        raise CdrError(f"{what}: string at byte {off} is not UTF-8") from None


def _count(buf: bytes, off: int, what: str, limit: int) -> tuple[int, int]:
    """(sequence length, offset of its first element) at ``off``; at most ``limit`` elements."""
    off = _pad(off, 4)
    try:
        (n,) = _U32.unpack_from(buf, off)
    except struct.error:
        raise CdrError(f"{what}: truncated at byte {off} (sequence length)") from None
    if n > limit:
        raise CdrError(f"{what}: sequence of {n} elements at byte {off} exceeds {limit}")
    return n, off + 4


def _doubles(buf: bytes, off: int, n: int, what: str) -> tuple[FloatArray, int]:
    """(float64 view of ``n`` doubles at ``off`` aligned to 8, offset after them)."""
    off = _pad(off, 8) if n else off
    end = off + 8 * n
    if end > len(buf):
        raise CdrError(f"{what}: truncated ({n} doubles at byte {off}, {len(buf)} bytes)")
    return np.frombuffer(buf, dtype="<f8", count=n, offset=off), end


class JointStateDecoder:
    """Decodes sensor_msgs/JointState bytes; the header frame and names are parsed once per
    layout: while the bytes from the frame id to the last name equal the previous message's,
    the cached names and offset are reused (a byte-equal prefix parses identically)."""

    def __init__(self, max_joints: int = 1024) -> None:
        self._max = max_joints
        self._prefix = b""
        self._names: tuple[str, ...] = ()

    def decode(self, buf: bytes) -> JointStateData:
        """The message in ``buf``.

        Raises:
            CdrError: truncated or malformed bytes, or another encapsulation.
        """
        what = "sensor_msgs/JointState"
        _check_header(buf, what)
        stamp = _stamp_ns(buf)
        start = 12
        end = start + len(self._prefix)
        if self._prefix and buf[start:end] == self._prefix:
            names, off = self._names, end
        else:
            _, off = _string(buf, start, what + " header.frame_id")
            n, off = _count(buf, off, what + " name", self._max)
            out = []
            for _ in range(n):
                name, off = _string(buf, off, what + " name")
                out.append(name)
            names = tuple(out)
            self._prefix, self._names = bytes(buf[start:off]), names
        n, off = _count(buf, off, what + " position", self._max)
        position, off = _doubles(buf, off, n, what + " position")
        n, off = _count(buf, off, what + " velocity", self._max)
        velocity, off = _doubles(buf, off, n, what + " velocity")
        n, off = _count(buf, off, what + " effort", self._max)
        _doubles(buf, off, n, what + " effort")
        return JointStateData(stamp, names, position, velocity if len(velocity) else None)


def decode_odometry(buf: bytes) -> OdometryData:
    """nav_msgs/Odometry bytes → :class:`OdometryData` (covariances are checked, not kept).

    Raises:
        CdrError: truncated or malformed bytes, or another encapsulation.
    """
    what = "nav_msgs/Odometry"
    _check_header(buf, what)
    stamp = _stamp_ns(buf)
    _, off = _string(buf, 12, what + " header.frame_id")
    _, off = _string(buf, off, what + " child_frame_id")
    values, _ = _doubles(buf, off, 7 + 36 + 6 + 36, what + " pose/twist")
    return OdometryData(stamp, values[0:7], values[43:49])


def decode_foot_contacts(buf: bytes, max_feet: int = 64) -> FootContactsData:
    """balance_msgs/FootContacts bytes → :class:`FootContactsData`.

    Raises:
        CdrError: truncated or malformed bytes, or another encapsulation.
    """
    what = "balance_msgs/FootContacts"
    _check_header(buf, what)
    stamp = _stamp_ns(buf)
    _, off = _string(buf, 12, what + " header.frame_id")
    n, off = _count(buf, off, what + " feet", max_feet)
    feet = []
    for _ in range(n):
        name, off = _string(buf, off, what + " feet.name")
        if off >= len(buf):
            raise CdrError(f"{what}: truncated at byte {off} (in_contact)")
        flag = buf[off]
        if flag > 1:
            raise CdrError(f"{what}: in_contact byte {flag} at byte {off} is not a bool")
        off = _pad(off + 1, 8)
        try:
            v = _DOUBLES9.unpack_from(buf, off)
        except struct.error:
            raise CdrError(f"{what}: truncated at byte {off} (wrench, cop)") from None
        off += _DOUBLES9.size
        feet.append(FootContactData(name, bool(flag), v[0:6], (v[6], v[7], v[8])))
    return FootContactsData(stamp, tuple(feet))


class _Layout:
    """A ``struct`` format for one CDR message, built field by field with CDR alignment."""

    def __init__(self) -> None:
        self.fmt = ["<"]
        self.off = _HDR

    def prim(self, code: str, size: int, count: int = 1) -> None:
        pad = (-(self.off - _HDR)) % size
        if pad:
            self.fmt.append(f"{pad}x")
        self.fmt.append(f"{count}{code}")
        self.off += pad + size * count

    def string(self, text: str) -> bytes:
        """Add a string field; return its value for the packed tuple (bytes with the NUL)."""
        data = text.encode() + b"\x00"
        self.prim("I", 4)
        self.fmt.append(f"{len(data)}s")
        self.off += len(data)
        return data

    def build(self) -> struct.Struct:
        return struct.Struct("".join(self.fmt))


def _point_stamped_struct() -> tuple[struct.Struct, bytes]:
    lay = _Layout()
    lay.prim("i", 4)
    lay.prim("I", 4)
    frame = lay.string(_WORLD)
    lay.prim("d", 8, 3)
    return lay.build(), frame


_POINT_STAMPED, _WORLD_BYTES = _point_stamped_struct()


def encode_point_stamped(stamp: int, point: Sequence[float] | FloatArray) -> bytes:
    """geometry_msgs/PointStamped (frame ``world``) bytes at ``stamp`` ns."""
    sec, nsec = divmod(int(stamp), 1_000_000_000)
    x, y, z = point.tolist() if isinstance(point, np.ndarray) else (float(c) for c in point)
    return ENCAPSULATION + _POINT_STAMPED.pack(sec, nsec, len(_WORLD_BYTES), _WORLD_BYTES, x, y, z)


class BalanceEstimateEncoder:
    """balance_msgs/BalanceEstimate bytes from a suite result, field for field as
    :func:`balance_estimators.bags.convert.balance_estimate_msg` (frame ``world``).

    One ``struct`` per support-polygon size (the only variable-length part besides the
    fixed point names), built on first use.
    """

    def __init__(self) -> None:
        self._structs: dict[tuple[int, tuple[str, ...]], tuple[struct.Struct, list[bytes]]] = {}

    def _layout(self, vertices: int, names: tuple[str, ...]) -> tuple[struct.Struct, list[bytes]]:
        lay = _Layout()
        lay.prim("i", 4)
        lay.prim("I", 4)
        strings = [lay.string(_WORLD)]
        lay.prim("d", 8, 18)  # com, com_velocity, angular_momentum, average_angular_velocity,
        lay.prim("?", 1)  # cog, cop; cop_valid
        lay.prim("I", 4)
        lay.prim("f", 4, 3 * vertices)  # support_polygon.points (Point32)
        lay.prim("B", 1)  # stance
        lay.prim("d", 8, 3)  # anchor
        for name in names:  # BalancePoint: name, point, valid, step_needed, status
            strings.append(lay.string(name))
            lay.prim("d", 8, 3)
            lay.prim("?", 1)
            lay.prim("?", 1)
            lay.prim("B", 1)
        lay.prim("d", 8, 4)  # sfpe_energy, sfpe_threshold, sfpe_alpha, compute_time
        return lay.build(), strings

    def encode(self, result: BalanceEstimateResult, stamp: int) -> bytes:
        """The serialized message for ``result`` stamped ``stamp`` ns."""
        poly = np.asarray(result.support_polygon, dtype=float).reshape(-1, 3)
        points = result.points
        key = (len(poly), tuple(p.name for p in points))
        layout = self._structs.get(key)
        if layout is None:
            layout = self._structs[key] = self._layout(*key)
        st, strings = layout
        sec, nsec = divmod(int(stamp), 1_000_000_000)
        vectors = np.concatenate(
            (
                result.com,
                result.com_velocity,
                result.angular_momentum,
                result.average_angular_velocity,
                result.cog,
                result.cop,
            )
        )
        values: list[object] = [sec, nsec, len(strings[0]), strings[0], *vectors.tolist()]
        values += [bool(result.cop_valid), len(poly), *poly.ravel().tolist(), int(result.stance)]
        values += np.asarray(result.anchor, dtype=float).tolist()
        for p, s in zip(points, strings[1:], strict=True):
            x, y, z = np.asarray(p.point, dtype=float).tolist()
            values += (len(s), s, x, y, z, bool(p.valid), bool(p.step_needed), int(p.status))
        values += (
            float(result.sfpe_energy),
            float(result.sfpe_threshold),
            float(result.sfpe_alpha),
            float(result.compute_time),
        )
        return ENCAPSULATION + st.pack(*values)
