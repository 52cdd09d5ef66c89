"""What ``inhand sweep reorient --param NAME=V1,V2,...`` sweeps, and how a value sets a trial.

NAME is a setting of :class:`ReorientExperimentConfig`: a field (``angle_deg``), a nested one
by dotted name (``controller.orientation_weight``, ``handover.final_hold_s``), one of the short
names in :data:`ALIASES` (``object``, ``axis``, ``point``, ``feedback``), or
``rotation_speed_deg_s``: the full rotation speed, deg/s, which sets the controller's step
theta per tick to speed x control period (the default 0.05 deg per 10 ms tick is 5 deg/s).

``object=random`` and ``axis=random`` give each trial the object and axis that reorient-suite
draws for it (:func:`~.suite.suite_trials`): the same draw at every grid point.
"""

from __future__ import annotations

from typing import Any

from inhand.errors import ConfigError
from inhand.experiments.sweep.fields import field_hint, leaf_fields, parse_value, replace_path
from inhand.experiments.sweep.grid import SweepParam, split_param_option

from .config import ReorientExperimentConfig, parse_axis
from .options import check_object, parse_point
from .world import hand_reach_m

__all__ = [
    "ALIASES",
    "RANDOM",
    "ROTATION_SPEED",
    "apply_params",
    "parse_param",
    "sweepable_names",
]

RANDOM = "random"
"""The value of ``object`` or ``axis`` that keeps each trial's own random draw."""

ROTATION_SPEED = "rotation_speed_deg_s"
"""The derived setting: the full rotation speed, deg/s (step theta per tick / control period)."""

ALIASES: dict[str, str] = {
    "object": "object_name",
    "axis": "axis_W",
    "point": "point_W",
    "feedback": "controller.feedback",
}
"""Short names of settings; a row's column carries the setting's own name."""

_NOT_SWEPT: dict[str, str] = {
    "seed": "each trial's seed is drawn from the sweep's --seed",
    "video": "a sweep writes no videos",
}


def _groups() -> list[str]:
    return sorted({n.split(".")[0] for n in leaf_fields(ReorientExperimentConfig) if "." in n})


def sweepable_names() -> list[str]:
    """Every name ``--param`` takes: the short names, the derived speed, every setting."""
    fields = [n for n in leaf_fields(ReorientExperimentConfig) if n not in _NOT_SWEPT]
    return [*ALIASES, ROTATION_SPEED, *fields]


def _unknown(name: str, exc: ConfigError) -> ConfigError:
    if "." in name or name in leaf_fields(ReorientExperimentConfig) or name in _groups():
        return ConfigError(f"unknown --param name {name!r}: {exc}")
    top = [n for n in sweepable_names() if "." not in n]
    groups = ", ".join(f"{g}.*" for g in _groups())
    return ConfigError(
        f"unknown --param name {name!r}; sweepable: {', '.join(top)}, or a nested setting by "
        f"dotted name ({groups}), e.g. controller.orientation_weight"
    )


def canonical_name(name: str) -> str:
    """The setting ``name`` stands for (a field's dotted name, or the derived speed);
    ConfigError naming it and listing what may be swept."""
    full = ALIASES.get(name, name)
    if full in _NOT_SWEPT:
        raise ConfigError(f"--param {name!r} cannot be swept: {_NOT_SWEPT[full]}")
    if full == ROTATION_SPEED:
        return full
    try:
        field_hint(ReorientExperimentConfig, full)
    except ConfigError as exc:
        raise _unknown(name, exc) from None
    return full


def _value(name: str, label: str) -> Any:
    """One value's text parsed for the setting ``name`` (canonical)."""
    where = f"--param {name}"
    if name == "object_name":
        return check_object(label)
    if name == "axis_W":
        return RANDOM if label == RANDOM else parse_axis(label.replace(":", ","))
    if name == "point_W" and label.lower() != "none":
        return parse_point(label.replace(":", ","), reach_m=hand_reach_m())
    if name == ROTATION_SPEED:
        speed = parse_value(label, float, where)
        if speed <= 0:
            raise ConfigError(f"{where}: {label!r} is not a speed > 0 (deg/s)")
        return speed
    return parse_value(label, field_hint(ReorientExperimentConfig, name), where)


def parse_param(text: str) -> SweepParam:
    """One ``--param NAME=V1,V2,...`` option as a :class:`SweepParam` (canonical name, values
    parsed); ConfigError naming the bad name or value."""
    name, labels = split_param_option(text)
    full = canonical_name(name)
    return SweepParam(name=full, labels=labels, values=tuple(_checked(full, s) for s in labels))


def _checked(name: str, label: str) -> Any:
    try:
        return _value(name, label)
    except ConfigError as exc:
        if str(exc).startswith("--param"):
            raise
        raise ConfigError(f"--param {name}={label}: {exc}") from None


def _apply(config: ReorientExperimentConfig, name: str, value: Any) -> ReorientExperimentConfig:
    if name == "axis_W" and value == RANDOM:
        return config  # the trial's own draw
    if name == ROTATION_SPEED:
        return replace_path(config, "controller.speed.step_deg", value * config.control_dt)
    return replace_path(config, name, value)


def apply_params(
    base: ReorientExperimentConfig, settings: list[tuple[SweepParam, int]]
) -> ReorientExperimentConfig:
    """``base`` with each (parameter, value index) set, the derived speed last (it reads the
    control period); ConfigError naming ``NAME=VALUE`` when the trial config refuses one."""
    ordered = sorted(settings, key=lambda s: s[0].name == ROTATION_SPEED)
    config = base
    for param, i in ordered:
        try:
            config = _apply(config, param.name, param.values[i])
        except ConfigError as exc:
            raise ConfigError(f"--param {param.name}={param.labels[i]}: {exc}") from None
    return config
