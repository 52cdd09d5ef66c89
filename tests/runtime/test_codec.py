"""The codec: every reading and message round-trips bit-exact; bad payloads are refused with a
DecodeError that names what was wrong."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from runtime_worlds import assert_same_array, assert_same_observation, assert_same_reading

from inhand.errors import TransportError
from inhand.runtime import messages as m
from inhand.runtime.codec import DecodeError, decode, encode
from inhand.sensors.readings import (
    Force3,
    JointEffort,
    JointState,
    OpticalDomeReading,
    PoseMeasurement,
    Reading,
    TactileImage,
    Wrench,
)

RNG = np.random.default_rng(7)


def _readings() -> dict[str, Reading]:
    r = RNG.standard_normal
    n = 41
    return {
        "encoders": JointState(t=0.1, q=r(16), names=tuple(f"j{i}" for i in range(16))),
        "effort": JointEffort(t=0.2, tau=r(4), names=("a", "b", "c", "d"), saturated=True),
        "tip": Force3(t=0.3, valid=False, force_S=r(3), frame="tip", saturated=True),
        "wrist": Wrench(t=0.4, force_S=r(3), torque_S=r(3), frame="ft"),
        "flat": TactileImage(t=0.5, force_n=r((4, 6)), pitch_m=0.003, frame="pad"),
        "dome": TactileImage(
            t=0.5,
            force_n=r((3, 5)),
            pitch_m=0.002,
            taxel_p_P=r((3, 5, 3)),
            taxel_n_P=r((3, 5, 3)),
            saturated=True,
            shear_P=r((3, 5, 3)),
        ),
        "marker": PoseMeasurement(
            t=1 / 3, p_AB=r(3), quat_AB=np.array([1.0, 0, 0, 0]), frame="obj", reference="cam"
        ),
        "optical": OpticalDomeReading(
            t=0.7,
            element_force_S=r((n, 3)),
            normal_force_n=np.abs(r(n)),
            shear_force_K=r((n, 2)),
            grey_value=np.abs(r(n)) * 1e4,
            centroid_displacement=r((n, 2)) * 1e-4,
            frame="dome_S",
            saturated=RNG.random(n) < 0.3,
        ),
        "nan": Force3(t=float("nan"), force_S=np.array([np.nan, np.inf, -0.0])),
    }


def _observation() -> m.ObservationMessage:
    return m.ObservationMessage(
        t=0.1 + 0.2,
        joints=JointState(t=0.3, q=RNG.standard_normal(16)),
        q_command=RNG.standard_normal(16),
        readings=_readings(),
    )


@pytest.mark.parametrize("name", list(_readings()))
def test_every_reading_round_trips_bit_exact(name: str) -> None:
    reading = _readings()[name]
    obs = m.ObservationMessage(
        t=0.0,
        joints=JointState(t=0.0, q=np.zeros(2)),
        q_command=np.zeros(2),
        readings={name: reading},
    )
    back = decode(encode(m.ObservationReply(seq=5, observation=obs)))
    assert isinstance(back, m.ObservationReply) and back.seq == 5
    assert_same_reading(reading, back.observation.readings[name])


def test_an_observation_round_trips_with_dtypes_and_shapes() -> None:
    msg = _observation()
    back = decode(encode(msg))
    assert isinstance(back, m.ObservationMessage)
    assert_same_observation(msg.to_observation(), back.to_observation())
    dome = back.readings["optical"]
    assert isinstance(dome, OpticalDomeReading)
    assert dome.saturated.dtype == np.bool_ and dome.saturated.shape == (41,)
    assert dome.element_force_S.flags.writeable  # a copy, not a view of the payload


def test_other_dtypes_and_byte_orders_keep_their_values() -> None:
    for a in (
        np.arange(6, dtype=np.int32).reshape(2, 3),
        np.arange(3, dtype=">f8"),
        np.zeros((0, 3)),
        np.ones(4, np.float32)[::2],
    ):
        obs = m.ObservationMessage(t=0.0, joints=JointState(t=0.0, q=a), q_command=np.zeros(1))
        back = decode(encode(obs))
        assert isinstance(back, m.ObservationMessage)
        q = back.joints.q
        assert q.shape == a.shape and q.dtype.kind == a.dtype.kind
        assert q.dtype.itemsize == a.dtype.itemsize and np.array_equal(q, a)


@pytest.mark.parametrize(
    "message",
    [
        m.InfoRequest(seq=1),
        m.ReadRequest(seq=2),
        m.WriteRequest(seq=3, command=m.CommandMessage(q_target=np.array([0.1, -0.2]))),
        m.StepRequest(seq=4, n_steps=5),
        m.ActionRequest(seq=5, name="release_object"),
        m.InfoReply(seq=6, t=1.25, dt=0.002),
        m.AckReply(seq=7, t=0.5),
        m.ErrorReply(seq=8, kind="plant_failure", reason="diverged"),
        m.CommandMessage(q_target=np.linspace(0, 1, 16)),
    ],
)
def test_every_message_round_trips(message: m.Message) -> None:
    back = decode(encode(message))
    assert type(back) is type(message)
    for name, value in vars(message).items():
        other = getattr(back, name)
        if isinstance(value, m.CommandMessage):
            assert_same_array(value.q_target, other.q_target)
        elif isinstance(value, np.ndarray):
            assert_same_array(value, other)
        else:
            assert other == value


def _tamper(message: m.Message, edit: object) -> bytes:
    """Re-frame ``message`` with its JSON header changed by ``edit(header)``."""
    frame = encode(message)
    (n,) = struct.unpack_from("<I", frame, 4)
    header = json.loads(frame[8 : 8 + n])
    edit(header)  # type: ignore[operator]
    raw = json.dumps(header).encode()
    return b"INHD" + struct.pack("<I", len(raw)) + raw + frame[8 + n :]


def _set(path: tuple[str, ...], value: object):  # type: ignore[no-untyped-def]
    def edit(h: dict) -> None:  # type: ignore[type-arg]
        for key in path[:-1]:
            h = h[key]
        h[path[-1]] = value

    return edit


STEP = m.StepRequest(seq=3, n_steps=2)


@pytest.mark.parametrize(
    ("payload", "kind", "words"),
    [
        (_tamper(STEP, _set(("v",), 99)), "version", "schema version 99"),
        (_tamper(STEP, _set(("body", "$f", "version"), 9)), "version", "schema version 9"),
        (_tamper(STEP, _set(("body", "$dc"), "LaunchRequest")), "unknown_type", "LaunchRequest"),
        (_tamper(STEP, _set(("body", "$dc"), "Force3")), "malformed", "not a message"),
        (_tamper(STEP, _set(("body", "$f", "n_steps"), "2")), "malformed", "n_steps"),
        (_tamper(STEP, _set(("body", "$f", "n_steps"), 0)), "malformed", "n_steps"),
        (_tamper(STEP, _set(("body", "$f", "extra"), 1)), "malformed", "unknown .'extra'."),
        (b"INHD\x00\x00", "malformed", "shorter than a header"),
        (b"XXXX" + struct.pack("<I", 2) + b"{}", "malformed", "bad magic"),
        (b"INHD" + struct.pack("<I", 99) + b"{}", "malformed", "overruns"),
        (b"INHD" + struct.pack("<I", 3) + b"{x]", "malformed", "not JSON"),
        (encode(m.CommandMessage(q_target=np.ones(4)))[:-8], "malformed", "overruns"),
        (encode(m.CommandMessage(q_target=np.ones(4))) + b"\x00", "malformed", "1 bytes after"),
    ],
)
def test_bad_payloads_are_refused_naming_what_is_wrong(
    payload: bytes, kind: str, words: str
) -> None:
    with pytest.raises(DecodeError, match=words) as info:
        decode(payload)
    assert info.value.kind == kind
    assert isinstance(info.value, TransportError)


def test_a_wrong_array_spec_is_refused() -> None:
    cmd = m.CommandMessage(q_target=np.ones(4))
    for spec, words in (
        ([0, "|O", [4]], "not allowed"),
        ([0, "<f8", [5]], "overruns"),
        ([1, "<f8", [4]], "expected 0"),
        ([0, "<f8", [-4]], "shape"),
    ):
        with pytest.raises(DecodeError, match=words):
            decode(_tamper(cmd, _set(("body", "$f", "q_target"), {"$nd": spec})))


def test_messages_check_their_fields() -> None:
    with pytest.raises(TransportError, match="finite"):
        m.CommandMessage(q_target=np.array([0.0, np.nan]))
    other = m.SCHEMA_VERSION + 1
    with pytest.raises(TransportError, match=f"version {other}"):
        m.ReadRequest(seq=1, version=other)
    with pytest.raises(TransportError, match="n_steps"):
        m.StepRequest(seq=1, n_steps=0)
    with pytest.raises(TransportError, match="not a message type"):
        encode(Force3(t=0.0, force_S=np.zeros(3)))  # type: ignore[arg-type]
