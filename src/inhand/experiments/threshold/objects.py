"""The s4 objects (Sec. VI): a wood block (hard) and a thin paper box (soft), and random ones of
stated stiffness.

A contact in MuJoCo has one compliance; here it is the dome's in series with the object's
surface: 1/K = 1/K_dome + 1/K_object (N/m). MuJoCo's contact stiffness is normalised by the
contact's effective mass (FACTS, s4: a 0.5 g box sank 6.7 mm where a 0.1 kg block sank 0.74 mm
with the same settings), so :func:`contact_solref` turns the stated K into the time constant
for the contact's inverse weight: with a constant impedance d (solimp d0 = d_width = d), MuJoCo's
reference spring k = 1 / (d^2 tau^2 zeta^2) and its steady penetration under a force F is
r = (1 - d) F w / (d k), w the inverse weight, so K = 1 / ((1 - d) d tau^2 zeta^2 w).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from inhand.checks import check_fields
from inhand.errors import ConfigError
from inhand.models.objects import ObjectSpec, get_object

__all__ = [
    "CONTACT_IMPEDANCE",
    "DOME_STIFFNESS_N_PER_M",
    "HARD_MIN_N_PER_M",
    "SOFT_MAX_N_PER_M",
    "S4Object",
    "contact_solref",
    "paper_box",
    "random_s4_object",
    "s4_object",
    "wood_block",
]

DOME_STIFFNESS_N_PER_M = 2500.0
"""The dome's silicone elements against a rigid surface, N/m (ours: 0.2 mm at 0.5 N; s4 gives
the elements' size, not their stiffness)."""
CONTACT_IMPEDANCE = 0.95
"""MuJoCo solimp d of every dome contact, constant over depth (a linear spring)."""
SOFT_MAX_N_PER_M = 600.0
"""Random soft objects' surface stiffness is drawn in [150, this] N/m."""
HARD_MIN_N_PER_M = 5000.0
"""Random hard objects' surface stiffness is drawn in [this, 1e5] N/m."""


@dataclass(frozen=True, kw_only=True)
class S4Object:
    """An object of s4 with its surface stiffness and its true hardness class.

    Attributes:
        spec: the rigid body (shape, size, mass, friction, crush force).
        stiffness_n_per_m: the surface's stiffness against a rigid probe, N/m (> 0).
        hardness: the class it belongs to, ``"hard"`` or ``"soft"`` (the ground truth the
            classifier is scored on).
    """

    spec: ObjectSpec
    stiffness_n_per_m: float
    hardness: str

    def __post_init__(self) -> None:
        check_fields(self, positive=("stiffness_n_per_m",))
        if self.hardness not in ("hard", "soft"):
            raise ConfigError(f"hardness must be 'hard' or 'soft', got {self.hardness!r}")

    @property
    def contact_stiffness_n_per_m(self) -> float:
        """Dome and surface in series, N/m."""
        return 1.0 / (1.0 / DOME_STIFFNESS_N_PER_M + 1.0 / self.stiffness_n_per_m)

    def describe(self) -> dict[str, object]:
        """The object for the record (results.json)."""
        return {
            **self.spec.describe(),
            "stiffness_n_per_m": self.stiffness_n_per_m,
            "contact_stiffness_n_per_m": self.contact_stiffness_n_per_m,
            "hardness": self.hardness,
        }


def wood_block() -> S4Object:
    """The catalog's ``wood_block`` (s4's wooden cube: 50 mm, 0.1 kg, friction 0.5, unbreakable)
    with a wood surface's stiffness, 1e5 N/m."""
    return S4Object(spec=get_object("wood_block"), stiffness_n_per_m=1.0e5, hardness="hard")


def paper_box() -> S4Object:
    """The catalog's ``paper_box`` (s4's thin paper cube of about 0.5 g: 40 mm, friction 0.6, a
    crush force of 1.5 N per contact) with a thin card wall's stiffness, 300 N/m (ours)."""
    return S4Object(spec=get_object("paper_box"), stiffness_n_per_m=300.0, hardness="soft")


def random_s4_object(rng: np.random.Generator) -> S4Object:
    """A box of random size (24-44 mm), hardness class (even odds) and stiffness (log-uniform in
    the class's range); soft ones are light (0.5-5 g) and crush at 1.5 N, hard ones weigh
    10-40 g."""
    hard = bool(rng.integers(2))
    side = float(rng.uniform(0.024, 0.044))
    lo, hi = (HARD_MIN_N_PER_M, 1.0e5) if hard else (150.0, SOFT_MAX_N_PER_M)
    k = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    mass = float(rng.uniform(0.010, 0.040) if hard else rng.uniform(0.0005, 0.005))
    spec = ObjectSpec(
        name=f"random-{'hard' if hard else 'soft'}-{k:.0f}",
        shape="box",
        size=(side / 2,) * 3,
        mass=mass,
        friction=float(rng.uniform(0.6, 1.0)),
        crush_force=None if hard else 1.5,
    )
    return S4Object(spec=spec, stiffness_n_per_m=k, hardness="hard" if hard else "soft")


def s4_object(name: str, rng: np.random.Generator) -> S4Object:
    """``wood-block``, ``paper-box`` or ``random`` (drawn from ``rng``)."""
    if name == "wood-block":
        return wood_block()
    if name == "paper-box":
        return paper_box()
    if name == "random":
        return random_s4_object(rng)
    raise ConfigError(f"unknown s4 object {name!r}; use wood-block, paper-box or random")


def contact_solref(stiffness_n_per_m: float, inverse_weight: float) -> tuple[float, float]:
    """(time constant s, damping ratio 1) giving a contact of ``stiffness_n_per_m`` between
    bodies of total inverse weight ``inverse_weight`` (1/kg) (module docstring)."""
    if not (stiffness_n_per_m > 0 and inverse_weight > 0):
        raise ConfigError(
            f"need stiffness > 0 and inverse weight > 0, got {stiffness_n_per_m}, {inverse_weight}"
        )
    d = CONTACT_IMPEDANCE
    tau = 1.0 / math.sqrt((1.0 - d) * d * stiffness_n_per_m * inverse_weight)
    return tau, 1.0
