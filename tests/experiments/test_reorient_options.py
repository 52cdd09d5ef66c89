"""The reorient options that need the hand: a point on the axis must lie within its reach."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from inhand.cli.main import main
from inhand.control.reorient_config import FeedbackMode
from inhand.errors import ConfigError
from inhand.experiments.reorient.options import modes, parse_point
from inhand.experiments.reorient.world import hand_reach_m
from inhand.models.registry import get_hand


def test_the_reach_bounds_every_fingertip_over_random_postures() -> None:
    """No joint vector within the limits puts a dome point farther from the palm than reach_m."""
    hand = get_hand("allegro").kinematics()
    reach = hand.reach_m
    assert reach == hand_reach_m()
    rng = np.random.default_rng(3)
    farthest = 0.0
    for f in hand.fingers:
        for _ in range(300):
            q = rng.uniform(f.lower, f.upper)
            p_WT = f.fk(q)[:3, 3]  # the dome centre
            farthest = max(farthest, float(np.linalg.norm(p_WT)) + f.tip_radius)
    assert farthest <= reach
    assert farthest > 0.7 * reach  # a bound, not a wild one (Allegro: about 0.23 m)
    assert 0.15 < reach < 0.3


def test_a_point_within_reach_is_kept_and_one_beyond_is_refused_naming_both() -> None:
    assert parse_point("0.08,0.01,0.025", reach_m=0.2) == (0.08, 0.01, 0.025)
    assert parse_point(None, reach_m=0.2) is None
    with pytest.raises(ConfigError, match=r"'1,1,1' is 1\.732 m .* at most 0\.200 m"):
        parse_point("1,1,1", reach_m=0.2)


def test_cli_refuses_a_point_out_of_reach_with_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert main(["run", "reorient", "--point", "1,1,1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "1,1,1" in err and "1.732 m" in err and f"{hand_reach_m():.3f} m" in err


def test_modes_are_both_or_one_and_a_bad_one_is_named() -> None:
    assert modes("both") == (FeedbackMode.TOUCH, FeedbackMode.NONE)
    assert modes("touch") == (FeedbackMode.TOUCH,) and modes("none") == (FeedbackMode.NONE,)
    with pytest.raises(ConfigError, match=r"'tuoch'.*both, touch, none"):
        modes("tuoch")
