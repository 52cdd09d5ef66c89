"""The reorient experiment with tactile fingertips, short: the grasp, the force loop and the
rotation run on taxel-dome readings (normal and shear), and those readings agree with the
simulator's contacts."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from inhand.control.fingertips import read_fingertips
from inhand.errors import ConfigError
from inhand.experiments.reorient.config import ReorientExperimentConfig
from inhand.experiments.reorient.run import TrialOutcome, run_trial
from inhand.experiments.reorient.world import ReorientWorld
from inhand.models.hands.allegro import tip_geom_name
from inhand.sensors.fingertip_force import contact_force_on_geom_W
from inhand.sensors.readings import TactileImage

CONFIG = ReorientExperimentConfig(
    angle_deg=5.0, rotation_time_limit_s=2.0, fingertip_sensor="tactile"
)
FINGERS = ("index", "middle", "ring", "thumb")


class _Probe:
    """Every 5th control tick of the rotation: per finger, the estimate from the readings and
    the simulator's own contact force (normal and friction) and force-weighted contact point
    (palm frame)."""

    def __init__(self) -> None:
        # finger, t s, est |f| N, true |f| N, force direction error deg, centroid point error m
        self.rows: list[tuple[str, float, float, float, float, float]] = []
        self.readings: list[object] = []
        self.world: ReorientWorld | None = None
        self.rotating = False
        self.ticks = 0

    def phase(self, name: str, world: ReorientWorld) -> None:
        self.rotating = name == "rotate"

    def frame(self, world: ReorientWorld) -> object:
        self.world = world
        return self.tick

    def tick(self) -> None:
        self.ticks += 1
        if not self.rotating or self.ticks % 5:
            return
        assert self.world is not None
        plant, m = self.world.plant, self.world.model
        d = plant.data
        obs = plant.read()
        self.readings.extend(obs.readings.values())
        tips = read_fingertips(self.world.hand, obs, min_force_n=0.3)
        at_blob = read_fingertips(self.world.hand, obs, min_force_n=0.3, tactile_point="centroid")
        palm = m.body("palm").id
        R_WP, p_WP = d.xmat[palm].reshape(3, 3), d.xpos[palm]
        c6 = np.zeros(6)
        for name in FINGERS:
            pad = m.geom(tip_geom_name(name, tactile=True)).id
            points, forces = [], []
            for i in range(d.ncon):
                con = d.contact[i]
                if pad in (con.geom1, con.geom2) and con.efc_address >= 0:
                    mujoco.mj_contactForce(m, d, i, c6)
                    points.append((con.pos - p_WP) @ R_WP)
                    forces.append(c6[0])
            if sum(forces) < 1.0 or not tips[name].contact.valid:
                continue
            p_true = np.average(points, axis=0, weights=forces)
            err = float(np.linalg.norm(at_blob[name].p_W - p_true))
            f_true = contact_force_on_geom_W(m, d, pad) @ R_WP  # on the pad, palm frame
            tip = tips[name]
            f_est = tip.X_WL[:3, :3] @ tip.contact.force_L
            cos = f_est @ f_true / np.linalg.norm(f_est) / np.linalg.norm(f_true)
            angle = float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
            n_f = float(np.linalg.norm(f_true))
            self.rows.append((name, d.time, tip.contact.force_n, n_f, angle, err))


@pytest.fixture(scope="module")
def probed() -> tuple[TrialOutcome, _Probe]:
    probe = _Probe()
    outcome = run_trial(CONFIG, frame_hook=probe.frame, phase_hook=probe.phase)
    return outcome, probe


def test_the_fingertips_report_taxel_images(probed: tuple[TrialOutcome, _Probe]) -> None:
    _, probe = probed
    assert probe.readings and all(isinstance(r, TactileImage) for r in probe.readings)
    lit = [int(np.count_nonzero(r.force_n > 0.01)) for r in probe.readings if r.valid]  # type: ignore[attr-defined]
    assert np.median(lit) >= 4  # soft pads: a multi-taxel footprint, not one point


def test_tactile_grasp_holds_and_turns_the_object_the_commanded_way(
    probed: tuple[TrialOutcome, _Probe],
) -> None:
    outcome, _ = probed
    rec = outcome.recorder
    phase = np.array(rec.strings("phase"))
    status = np.array(rec.strings("status"))
    assert status[phase == "grasp"][-1] == "holding", "no settled grasp on tactile readings"
    rot = phase == "rotate"
    assert np.mean(rec.column("n_contacts")[rot] == 4) > 0.95
    m = outcome.result.metrics
    assert m["dropped"] is False
    assert 1.0 < m["achieved_angle_deg"] < 1.2 * CONFIG.angle_deg
    assert m["off_axis_deg"] < 20.0


def test_the_force_loop_closes_on_the_tactile_force(probed: tuple[TrialOutcome, _Probe]) -> None:
    """The s1 force rule drives each finger's measured (blob) force to its target."""
    outcome, probe = probed
    rec = outcome.recorder
    t = rec.column("t")
    for f in FINGERS:
        rows = [r for r in probe.rows if r[0] == f]
        assert len(rows) > 5, f
        idx = np.searchsorted(t, [r[1] for r in rows])
        np.testing.assert_array_equal(t[idx], [r[1] for r in rows])  # the same ticks
        target = rec.column(f"target_{f}_n")[idx]
        measured = np.array([r[2] for r in rows])
        ok = np.isfinite(target)
        assert ok.mean() > 0.9, f
        rel = np.abs(measured[ok] - target[ok]) / target[ok]
        assert np.median(rel) < 0.2, (f, np.median(rel))


def test_tactile_estimates_match_the_simulated_contacts(
    probed: tuple[TrialOutcome, _Probe],
) -> None:
    _, probe = probed
    assert len(probe.rows) > 20
    est = np.array([r[2] for r in probe.rows])
    true = np.array([r[3] for r in probe.rows])
    angle = np.array([r[4] for r in probe.rows])
    err = np.array([r[5] for r in probe.rows])
    # with shear, the estimate is the total force on the tip (normal and friction), less the
    # taxels under the arrays' 5 mN reporting threshold
    ratio = est / true
    assert 0.95 < np.median(ratio) <= 1.02, np.median(ratio)
    assert np.median(angle) < 5.0, np.median(angle)  # deg (17 without shear: the friction)
    # the blob centroid's point to within a taxel spacing (4.1 mm on the 9 x 9 dome)
    assert np.median(err) < 0.003, np.median(err)


def test_results_echo_the_fingertip_sensor(probed: tuple[TrialOutcome, _Probe]) -> None:
    outcome, _ = probed
    doc = json.loads(json.dumps(outcome.result.to_dict()))
    assert doc["config"]["fingertip_sensor"] == "tactile"
    assert doc["config"]["tactile_rate_hz"] == 250.0
    assert doc["config"]["tactile_shear"] is True


def test_bad_fingertip_sensor_or_rate_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"'optical'.*force, tactile"):
        ReorientExperimentConfig(fingertip_sensor="optical")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="tactile_rate_hz"):
        ReorientExperimentConfig(fingertip_sensor="tactile", tactile_rate_hz=0.0)
    with pytest.raises(ConfigError, match="tactile_shear"):
        ReorientExperimentConfig(fingertip_sensor="tactile", tactile_shear="yes")  # type: ignore[arg-type]
