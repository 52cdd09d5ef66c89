"""Command-line options shared by the reorientation experiments, parsed into checked values."""

from __future__ import annotations

import argparse
import math

from inhand.control.reorient_config import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.values import parse_triple
from inhand.models.objects import CATALOG
from inhand.runtime.plant_host import TRANSPORTS, Transport, check_transport

from .config import FINGERTIP_SENSORS, PALMS, FingertipSensor, PalmMount

__all__ = [
    "MODES",
    "add_fingertip_sensor",
    "add_modes",
    "add_palm",
    "add_speed",
    "add_transport",
    "check_object",
    "fingertip_sensor",
    "modes",
    "palm",
    "parse_point",
    "speed",
    "transport",
]


def parse_point(text: str | None, *, reach_m: float) -> tuple[float, float, float] | None:
    """``X,Y,Z`` (m, palm frame) as three finite floats within the hand's reach; None stays None.

    Args:
        text: the option's value.
        reach_m: how far from the palm origin the fingertips reach, m
            (:attr:`~inhand.kinematics.hand.HandKinematics.reach_m`): a point on the axis
            farther than this puts every fingertip's circle out of reach.
    """
    point = parse_triple(text, "point (m, palm frame)")
    if point is not None:
        distance = math.hypot(*point)
        if distance > reach_m:
            raise ConfigError(
                f"point {text!r} is {distance:.3f} m from the palm; it must lie within the "
                f"fingertips' reach, at most {reach_m:.3f} m from the palm origin (m, palm frame)"
            )
    return point


def check_object(name: str, *, random_ok: bool = True) -> str:
    """A catalog object name (or "random"); ConfigError listing the catalog otherwise."""
    if (random_ok and name == "random") or name in CATALOG:
        return name
    choices = ("'random' or one of " if random_ok else "one of ") + ", ".join(sorted(CATALOG))
    raise ConfigError(f"unknown object {name!r}; use {choices}")


def _add_choice(p: argparse.ArgumentParser, flag: str, choices: tuple[str, ...], text: str) -> None:
    """An option taking one of ``choices`` (the first the default), checked when parsed into
    a config so the error names the bad value and the choices."""
    p.add_argument(flag, default=choices[0], metavar="{" + ",".join(choices) + "}", help=text)


def add_fingertip_sensor(p: argparse.ArgumentParser) -> None:
    """The ``--fingertip-sensor`` option shared by the three experiments."""
    _add_choice(p, "--fingertip-sensor", FINGERTIP_SENSORS,
                "force: 3-axis force domes (s1, default); tactile: taxel domes read as a contact "
                "blob")  # fmt: skip


def fingertip_sensor(text: str) -> FingertipSensor:
    """The option's value, checked."""
    if text not in FINGERTIP_SENSORS:
        raise ConfigError(
            f"--fingertip-sensor {text!r} unknown; use one of {', '.join(FINGERTIP_SENSORS)}"
        )
    return "tactile" if text == "tactile" else "force"


def add_transport(p: argparse.ArgumentParser) -> None:
    """The ``--transport`` option: where the plant runs (the controllers are the same)."""
    p.add_argument(
        "--transport",
        default="local",
        metavar="{" + ",".join(TRANSPORTS) + "}",
        help="local: the plant in this process (default); inproc: behind an in-process plant "
        "server and RemotePlant; zenoh: a spawned plant process over zenoh on loopback",
    )


def transport(text: str) -> Transport:
    """The option's value, checked."""
    return check_transport(text)


def add_palm(p: argparse.ArgumentParser) -> None:
    """The ``--palm`` option: how the hand is mounted (the controller is the same)."""
    text = "the hand's mount: palm up (default, as in s1), side (palm vertical) or down"
    _add_choice(p, "--palm", PALMS, text)


def palm(text: str) -> PalmMount:
    """The option's value, checked."""
    for name in ("up", "side", "down"):
        if text == name:
            return name
    raise ConfigError(f"--palm {text!r} unknown; use one of {', '.join(PALMS)}")


def add_speed(p: argparse.ArgumentParser) -> None:
    """The ``--speed`` option: the commanded rotation speed, deg/s."""
    p.add_argument(
        "--speed",
        type=float,
        default=None,
        metavar="DEG_S",
        help="commanded rotation speed, deg/s (default: the controller's, 5 deg/s: s1's 0.05 "
        "deg per 10 ms tick)",
    )


def speed(value: float | None) -> float | None:
    """The option's value, checked: None (the default) or a finite speed > 0 deg/s."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ConfigError(f"--speed {value!r} must be a finite number > 0 (deg/s)")
    return value


MODES = ("both", "touch", "none")
"""The suite's ``--modes`` choices: both feedback modes side by side, or one of them."""


def add_modes(p: argparse.ArgumentParser) -> None:
    """The ``--modes`` option: which feedback modes a suite runs."""
    _add_choice(p, "--modes", MODES,
                "both (default): touch feedback and the paper's loop side by side; touch or "
                "none: that mode alone")  # fmt: skip


def modes(text: str) -> tuple[FeedbackMode, ...]:
    """The option's value as feedback modes, checked."""
    if text == "both":
        return (FeedbackMode.TOUCH, FeedbackMode.NONE)
    for mode in (FeedbackMode.TOUCH, FeedbackMode.NONE):
        if text == mode.value:
            return (mode,)
    raise ConfigError(f"--modes {text!r} unknown; use one of {', '.join(MODES)}")
