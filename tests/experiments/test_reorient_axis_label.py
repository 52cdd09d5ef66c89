"""The run names its axis as a person writes it: ``x``, ``(1, 1, 0)``, never a raw float tuple,
in the headline and in both figures' titles."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inhand.errors import ConfigError
from inhand.experiments.reorient.config import ReorientExperimentConfig, axis_label, parse_axis
from inhand.experiments.reorient.experiment import ReorientExperiment
from inhand.experiments.reorient.outputs import run_title
from inhand.experiments.reorient.world import trial_object, trial_world


@pytest.mark.parametrize(
    ("text", "label"),
    [
        ("x", "x"),
        ("Y", "y"),
        ("0,0,3", "z"),
        ("-1,0,0", "-x"),
        ("1,1,0", "(1, 1, 0)"),
        ("2,2,0", "(1, 1, 0)"),
        ("-1,2,0", "(-1, 2, 0)"),
        ("2,3,0", "(2, 3, 0)"),
        ("0.5,0.5,0.5", "(1, 1, 1)"),
        ("1,0.3,0.7", "(10, 3, 7)"),
        ("1,0.123,0.5", "(0.89, 0.11, 0.44)"),
    ],
)
def test_the_axis_reads_as_given_or_in_smallest_whole_numbers(text: str, label: str) -> None:
    assert axis_label(parse_axis(text)) == label


def test_the_label_names_the_same_axis_it_was_made_from() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        u = parse_axis(",".join(f"{v:.6f}" for v in rng.normal(size=3)))
        shown = axis_label(u)
        back = parse_axis(shown.strip("()").replace(" ", ""))
        assert np.degrees(np.arccos(np.clip(np.dot(back, u), -1, 1))) < 1.0, (u, shown)


def test_a_zero_axis_is_refused() -> None:
    with pytest.raises(ConfigError):
        axis_label((0.0, 0.0, 0.0))


@pytest.mark.parametrize(
    ("axis", "shown"), [((1.0, 0.0, 0.0), "axis x"), ((1.0, 1.0, 0.0), "axis (1, 1, 0)")]
)
def test_headline_and_titles_name_the_axis_as_a_person_writes_it(
    axis: tuple[float, float, float], shown: str
) -> None:
    for cfg in (
        ReorientExperimentConfig(axis_W=axis, angle_deg=-20.0),
        ReorientExperimentConfig(axis_W=tuple(parse_axis(",".join(map(str, axis)))), angle_deg=-20),
    ):
        headline = ReorientExperiment().headline(cfg)
        assert f"about {shown} by -20 deg" in headline, headline
        title = run_title(cfg, "allegro", "cube_50")
        assert f"{shown.replace('axis ', 'axis u = ')}, gamma = -20 deg" in title, title
        for text in (headline, title):
            assert "0.707" not in text and "1.0," not in text


def test_the_headline_says_what_a_random_object_drew_and_names_the_point() -> None:
    cfg = ReorientExperimentConfig(object_name="random", seed=7)
    obj = trial_world(cfg).obj  # what the run builds
    assert trial_object(cfg).describe() == obj.describe()
    headline = ReorientExperiment().headline(cfg)
    drawn = f"{obj.mass * 1e3:.0f} g, mu {obj.friction:.2f}, {2e3 * obj.bounding_radius:.0f} mm"
    assert f"random {obj.shape} (seed 7: {drawn} across)" in headline, headline
    other = ReorientExperiment().headline(dataclasses.replace(cfg, seed=8))
    assert other != headline  # another seed, another object
    pointed = ReorientExperimentConfig(point_W=(0.08, 0.0, 0.03))
    assert "about axis x through (0.08, 0, 0.03) m by 35 deg" in (
        ReorientExperiment().headline(pointed)
    )
