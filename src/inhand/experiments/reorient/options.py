"""Command-line options shared by the reorientation experiments, parsed into checked values."""

from __future__ import annotations

import argparse

from inhand.errors import ConfigError
from inhand.experiments.values import parse_triple
from inhand.models.objects import CATALOG
from inhand.runtime.plant_host import TRANSPORTS, Transport, check_transport

from .config import FINGERTIP_SENSORS, FingertipSensor

__all__ = [
    "add_fingertip_sensor",
    "add_transport",
    "check_object",
    "fingertip_sensor",
    "parse_point",
    "transport",
]


def parse_point(text: str | None) -> tuple[float, float, float] | None:
    """``X,Y,Z`` (m, palm frame) as three finite floats; None stays None."""
    return parse_triple(text, "point (m, palm frame)")


def check_object(name: str, *, random_ok: bool = True) -> str:
    """A catalog object name (or "random"); ConfigError listing the catalog otherwise."""
    if (random_ok and name == "random") or name in CATALOG:
        return name
    choices = ("'random' or one of " if random_ok else "one of ") + ", ".join(sorted(CATALOG))
    raise ConfigError(f"unknown object {name!r}; use {choices}")


def add_fingertip_sensor(p: argparse.ArgumentParser) -> None:
    """The ``--fingertip-sensor`` option shared by the three experiments."""
    p.add_argument(
        "--fingertip-sensor",
        default="force",
        metavar="{" + ",".join(FINGERTIP_SENSORS) + "}",
        help="force: 3-axis force domes (s1, default); tactile: taxel domes read as a contact blob",
    )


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
