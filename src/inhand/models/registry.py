"""The robot registry: name -> :class:`~inhand.models.robot.RobotDescription`.

Adding a robot is one module with its description plus one line here (as dm_control's suite
and ManiSkill's ``register_agent``): ``inhand list`` and every experiment pick robots by name.
A duplicate name is an error, not a warning.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, TypeVar, cast

from inhand.errors import ConfigError
from inhand.kinematics.hand import HandKinematics
from inhand.models.arms import kuka_pair, planar_dual_arm_robot, s4_arm_robot
from inhand.models.hands import allegro, leap
from inhand.models.robot import RobotDescription

__all__ = ["ROBOTS", "get_hand", "get_robot", "register_robot", "unregister_robot"]

D = TypeVar("D", bound=RobotDescription[Any])

_ROBOTS: dict[str, RobotDescription[Any]] = {}
ROBOTS: Mapping[str, RobotDescription[Any]] = MappingProxyType(_ROBOTS)
"""Every registered robot by name (read-only; change it with :func:`register_robot`)."""


def register_robot(description: D) -> D:
    """Add ``description`` under its name; ConfigError if the name is taken. Returns it."""
    if not isinstance(description, RobotDescription):
        raise ConfigError(f"register_robot takes a RobotDescription, got {type(description)}")
    if description.name in _ROBOTS:
        raise ConfigError(
            f"a robot named {description.name!r} is already registered; the registered robots "
            f"are {sorted(_ROBOTS)}"
        )
    _ROBOTS[description.name] = description
    return description


def unregister_robot(name: str) -> None:
    """Remove the robot ``name`` (e.g. one a test registered); ConfigError if unknown."""
    get_robot(name)
    del _ROBOTS[name]


def get_robot(name: str) -> RobotDescription[Any]:
    """The robot called ``name``; ConfigError listing the registered robots otherwise."""
    try:
        return _ROBOTS[name]
    except KeyError:
        raise ConfigError(
            f"unknown robot {name!r}; the registered robots are {', '.join(sorted(_ROBOTS))}"
        ) from None


def get_hand(name: str) -> RobotDescription[HandKinematics]:
    """The robot ``name``, checked to be a hand (its kinematics a HandKinematics)."""
    robot = get_robot(name)
    if not isinstance(robot.kinematics(), HandKinematics):
        hands = [
            n for n, r in sorted(_ROBOTS.items()) if isinstance(r.kinematics(), HandKinematics)
        ]
        raise ConfigError(f"robot {name!r} is not a hand; the hands are {', '.join(hands)}")
    return cast(RobotDescription[HandKinematics], robot)


for _builtin in (
    allegro.DESCRIPTION,
    leap.DESCRIPTION,
    planar_dual_arm_robot.DESCRIPTION,
    kuka_pair.DESCRIPTION,
    s4_arm_robot.DESCRIPTION,
):
    register_robot(_builtin)
