"""s3 contact force planning (Sec. II.C): f_c = f_ope + f_int,R + f_int,mu on fragile objects."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from inhand.control.rigidity_forces import (  # _constraint_rows: the module's own pyramids
    ContactForcePlan,
    RigidityForceConfig,
    _constraint_bounds,
    _constraint_rows,
    grasp_matrix,
    plan_contact_forces,
    quasi_static_wrench,
)
from inhand.errors import ConfigError
from inhand.spatial.rigidity import complete_graph, rigidity_matrix

EGG_SEMI_AXES_M = np.array([0.0215, 0.0215, 0.0285])  # 43 x 43 x 57 mm
EGG_MASS_KG = 0.0525
EGG_CRUSH_N = 25.0
CUP_MASS_KG = 0.008
CUP_CRUSH_N = 1.5
GRAVITY = {"palm up": (0.0, 0.0, -9.81), "sideways": (-9.81, 0.0, 0.0), "palm down": (0, 0, 9.81)}


def egg_contacts(az_deg: np.ndarray, el_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points on the egg (centred at the origin) and their inward normals."""
    az, el = np.radians(az_deg), np.radians(el_deg)
    u = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
    p = u * EGG_SEMI_AXES_M
    grad = p / EGG_SEMI_AXES_M**2
    return p, -grad / np.linalg.norm(grad, axis=1, keepdims=True)


def cup_contacts() -> tuple[np.ndarray, np.ndarray]:
    """Four contacts on a cup's tapered wall (radius 25 mm at the base, 35 mm at 80 mm)."""
    az = np.radians([0.0, 100.0, 180.0, 260.0])
    z = np.array([0.040, 0.050, 0.045, 0.055])
    taper = 0.010 / 0.080  # dr/dz
    r = 0.025 + taper * z
    p = np.stack([r * np.cos(az), r * np.sin(az), z], axis=1)
    n = np.stack([-np.cos(az), -np.sin(az), np.full(4, taper)], axis=1)
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


EGG_CONFIG = RigidityForceConfig(mu=0.6, f_max_n=0.4 * EGG_CRUSH_N, squeeze_n=0.5)
CUP_CONFIG = RigidityForceConfig(mu=0.65, f_max_n=0.5 * CUP_CRUSH_N, squeeze_n=0.2)


def net_wrench(G: np.ndarray, F: np.ndarray) -> np.ndarray:
    return G @ F.reshape(-1)


def assert_plan_holds(
    plan: ContactForcePlan,
    p: np.ndarray,
    p_o: np.ndarray,
    n: np.ndarray,
    w: np.ndarray,
    cfg: RigidityForceConfig,
) -> None:
    """Eq. 2 exact, internal forces internal, every contact in its cone, floor <= f_n <= f_max."""
    assert plan.feasible, plan.reason
    G = grasp_matrix(p, p_o)
    scale = 1.0 + np.linalg.norm(w)
    assert np.allclose(net_wrench(G, plan.f_c_B), w, atol=1e-9 * scale, rtol=0.0)
    assert np.allclose(plan.residual_wrench_B, 0.0, atol=1e-9 * scale)
    assert np.allclose(net_wrench(G, plan.f_ope_B), w, atol=1e-9 * scale)
    assert np.allclose(net_wrench(G, plan.f_int_R_B), 0.0, atol=1e-9 * scale)
    assert np.allclose(net_wrench(G, plan.f_int_mu_B), 0.0, atol=1e-9 * scale)
    assert np.allclose(plan.f_ope_B + plan.f_int_R_B + plan.f_int_mu_B, plan.f_c_B)
    fn = np.einsum("ij,ij->i", plan.f_c_B, n)
    assert np.allclose(fn, plan.normal_forces_n)
    ft = np.linalg.norm(plan.f_c_B - fn[:, None] * n, axis=1)
    tol = 1e-6
    assert np.all(ft <= cfg.mu_effective * fn + tol), (ft, fn)  # the circular cone with margin
    assert np.all(fn >= cfg.floor_n - tol)
    assert np.all(fn <= cfg.f_max_n + tol)
    assert np.all(plan.lambda_n_per_m >= 0.0)


def test_grasp_matrix_gives_net_force_and_torque_about_p_o() -> None:
    p = np.array([[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.03]])
    p_o = np.array([0.0, 0.0, 0.01])
    f = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 2.0], [3.0, 0.0, 0.0]])
    expected_tau = sum(np.cross(pi - p_o, fi) for pi, fi in zip(p, f, strict=True))
    w = grasp_matrix(p, p_o) @ f.reshape(-1)
    assert np.allclose(w[:3], f.sum(axis=0))
    assert np.allclose(w[3:], expected_tau)


def test_quasi_static_wrench_holds_the_weight() -> None:
    w = quasi_static_wrench(0.5, [0.0, 0.0, -9.81], a_B=[1.0, 0.0, 0.0])
    assert np.allclose(w, [0.5, 0.0, 0.5 * 9.81, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("palm", list(GRAVITY))
def test_egg_is_held_in_every_palm_orientation_well_below_its_crush_force(palm: str) -> None:
    p, n = egg_contacts(np.array([0.0, 95.0, 180.0, 265.0]), np.array([-10.0, 15.0, 5.0, -20.0]))
    p_o = np.zeros(3)
    w = quasi_static_wrench(EGG_MASS_KG, GRAVITY[palm])
    plan = plan_contact_forces(p, p_o, n, w, EGG_CONFIG)
    assert_plan_holds(plan, p, p_o, n, w, EGG_CONFIG)
    assert plan.normal_forces_n.max() < 0.1 * EGG_CRUSH_N
    # s3 Sec. III.B.3: the rigid contact solution does not change with the gravity load
    up = plan_contact_forces(
        p, p_o, n, quasi_static_wrench(EGG_MASS_KG, GRAVITY["palm up"]), EGG_CONFIG
    )
    assert np.allclose(plan.f_int_R_B, up.f_int_R_B)


def test_empty_cup_is_held_below_its_crush_force() -> None:
    p, n = cup_contacts()
    p_o = np.array([0.0, 0.0, 0.045])
    w = quasi_static_wrench(CUP_MASS_KG, GRAVITY["palm up"])
    plan = plan_contact_forces(p, p_o, n, w, CUP_CONFIG)
    assert_plan_holds(plan, p, p_o, n, w, CUP_CONFIG)
    assert np.all(plan.normal_forces_n < CUP_CRUSH_N)


def test_heavy_slippery_object_is_reported_infeasible_not_raised() -> None:
    th = np.radians([0.0, 90.0, 180.0, 270.0])
    p = np.stack([0.03 * np.cos(th), 0.03 * np.sin(th), np.zeros(4)], axis=1)
    n = -p / 0.03
    cfg = RigidityForceConfig(mu=0.05, f_max_n=10.0, squeeze_n=2.0)
    w = quasi_static_wrench(1.0, GRAVITY["palm up"])
    plan = plan_contact_forces(p, np.zeros(3), n, w, cfg)
    assert not plan.feasible
    assert "infeasible" in plan.reason and "9.81 N" in plan.reason
    # the best plan without the friction term: it still balances the load, but not in the cones
    assert np.array_equal(plan.f_int_mu_B, np.zeros((4, 3)))
    assert np.allclose(plan.f_c_B, plan.f_ope_B + plan.f_int_R_B)
    assert np.allclose(plan.residual_wrench_B, 0.0, atol=1e-12)


def test_two_contacts_cannot_twist_about_their_line() -> None:
    p = np.array([[0.02, 0.0, 0.0], [-0.02, 0.0, 0.0]])
    n = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    cfg = RigidityForceConfig(mu=0.6, f_max_n=5.0, squeeze_n=1.0)
    plan = plan_contact_forces(p, np.zeros(3), n, np.array([0, 0, 0, 0.01, 0, 0.0]), cfg)
    assert not plan.feasible and "rank 5" in plan.reason
    assert plan.residual_wrench_B[3] == pytest.approx(-0.01)
    # an opposed pair does carry a load along z through friction
    w = quasi_static_wrench(0.05, GRAVITY["palm up"])
    held = plan_contact_forces(p, np.zeros(3), n, w, cfg)
    assert_plan_holds(held, p, np.zeros(3), n, w, cfg)


def test_min_norm_manipulation_force_has_no_internal_part() -> None:
    p, n = egg_contacts(np.array([0.0, 95.0, 180.0, 265.0]), np.array([-10.0, 15.0, 5.0, -20.0]))
    w = np.array([0.1, -0.2, 0.5, 0.002, -0.001, 0.003])
    plan = plan_contact_forces(p, np.zeros(3), n, w, EGG_CONFIG)
    G = grasp_matrix(p, np.zeros(3))
    assert np.allclose(plan.f_ope_B.reshape(-1), np.linalg.pinv(G) @ w)
    # for K4 in general position G's null space is the row space of R: f_ope is orthogonal to
    # every internal force, i.e. R f_ope = 0 (a rigid field of forces)
    R = rigidity_matrix(p, complete_graph(4))
    assert np.allclose(R @ plan.f_ope_B.reshape(-1), 0.0, atol=1e-12)


def test_rigidity_force_reaches_the_squeeze_on_a_regular_tetrahedron() -> None:
    p = 0.03 * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)
    n = -p / np.linalg.norm(p, axis=1, keepdims=True)
    plan = plan_contact_forces(p, np.zeros(3), n, np.zeros(6), EGG_CONFIG)
    assert np.allclose(np.einsum("ij,ij->i", plan.f_int_R_B, n), 0.5, rtol=1e-4)
    # central pairwise forces only: each contact is pushed straight to the centre
    assert np.allclose(plan.f_int_R_B, 0.5 * n, rtol=1e-4)
    assert np.allclose(plan.f_int_mu_B, 0.0, atol=1e-9)  # already inside every cone
    assert np.allclose(plan.lambda_n_per_m, plan.lambda_n_per_m[0])


def test_friction_force_lifts_a_too_small_squeeze_into_the_cones() -> None:
    p, n = cup_contacts()
    p_o = np.array([0.0, 0.0, 0.045])
    cfg = RigidityForceConfig(mu=0.65, f_max_n=0.75, squeeze_n=0.0, floor_n=0.02)
    w = quasi_static_wrench(0.058, GRAVITY["sideways"])  # the water-filled cup, sideways
    plan = plan_contact_forces(p, p_o, n, w, cfg)
    assert np.abs(plan.f_int_mu_B).max() > 0.05  # the QP had to act
    assert_plan_holds(plan, p, p_o, n, w, cfg)


@given(
    st.lists(st.floats(-30.0, 30.0), min_size=4, max_size=4),
    st.lists(st.floats(-15.0, 15.0), min_size=4, max_size=4),
    st.tuples(*(st.floats(-1.0, 1.0),) * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
)
@settings(max_examples=60, deadline=None)
def test_spread_egg_grasps_hold_under_any_gravity(
    jitter_az: list[float], el: list[float], g_dir: tuple[float, float, float]
) -> None:
    """Four fingers within 30 deg of a cross and 15 deg of the waist (every corner of that
    range was checked feasible once)."""
    az = np.array([0.0, 90.0, 180.0, 270.0]) + np.array(jitter_az)
    p, n = egg_contacts(az, np.array(el))
    g = 9.81 * np.array(g_dir) / np.linalg.norm(g_dir)
    p_o = np.array([0.0, 0.0, 0.005])
    w = quasi_static_wrench(EGG_MASS_KG, g)
    plan = plan_contact_forces(p, p_o, n, w, EGG_CONFIG)
    assert_plan_holds(plan, p, p_o, n, w, EGG_CONFIG)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mu": -0.1}, r"mu must be finite and > 0, got -0\.1"),
        ({"f_max_n": math.nan}, "f_max_n"),
        ({"friction_margin": 1.0}, r"friction_margin must be < 1, got 1\.0"),
        ({"squeeze_n": 12.0}, r"squeeze_n \(12\.0 N\)"),
        ({"floor_n": 10.0}, r"floor_n \(10\.0 N\)"),
        ({"pyramid_sides": 2}, r"pyramid_sides must be an integer >= 3, got 2"),
        ({"solver": "nope"}, "'nope' is not installed"),
    ],
)
def test_config_names_the_bad_value(kwargs: dict[str, object], match: str) -> None:
    base: dict[str, object] = {"mu": 0.6, "f_max_n": 10.0, "squeeze_n": 0.5}
    with pytest.raises(ConfigError, match=match):
        RigidityForceConfig(**{**base, **kwargs})  # type: ignore[arg-type]


def test_bad_inputs_raise_config_errors() -> None:
    p, n = cup_contacts()
    w = np.zeros(6)
    with pytest.raises(ConfigError, match="n_BC"):
        plan_contact_forces(p, np.zeros(3), n[:3], w, CUP_CONFIG)
    with pytest.raises(ConfigError, match="zero normal"):
        plan_contact_forces(p, np.zeros(3), 0.0 * n, w, CUP_CONFIG)
    with pytest.raises(ConfigError, match="w_B"):
        plan_contact_forces(p, np.zeros(3), n, np.zeros(3), CUP_CONFIG)
    with pytest.raises(ConfigError, match="3 vertices for 4 contacts"):
        plan_contact_forces(p, np.zeros(3), n, w, CUP_CONFIG, graph=complete_graph(3))


def test_friction_force_pulls_an_overloaded_contact_back_to_f_max() -> None:
    p, n = cup_contacts()
    p_o = np.array([0.0, 0.0, 0.045])
    cfg = RigidityForceConfig(mu=0.65, f_max_n=0.75, squeeze_n=0.75)
    w = quasi_static_wrench(0.058, GRAVITY["sideways"])
    plan = plan_contact_forces(p, p_o, n, w, cfg)
    before = np.einsum("ij,ij->i", plan.f_ope_B + plan.f_int_R_B, n)
    assert before.max() > cfg.f_max_n + 0.05  # squeeze plus load would overload a contact
    assert_plan_holds(plan, p, p_o, n, w, cfg)
    assert plan.normal_forces_n.max() == pytest.approx(cfg.f_max_n, abs=1e-6)


@given(
    st.lists(st.floats(-45.0, 45.0), min_size=4, max_size=4),
    st.lists(st.floats(-40.0, 40.0), min_size=4, max_size=4),
    st.tuples(*(st.floats(-1.0, 1.0),) * 3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.floats(0.05, 0.3),
)
@settings(max_examples=60, deadline=None)
def test_reported_feasibility_matches_a_linear_program_over_all_contact_forces(
    jitter_az: list[float], el: list[float], g_dir: tuple[float, float, float], mass_kg: float
) -> None:
    """The QP searches only G's null space; any f_c with G f_c = w is base + such a force, so
    the plan must be feasible exactly when some f_c meets the same linear constraints."""
    az = np.array([0.0, 90.0, 180.0, 270.0]) + np.array(jitter_az)
    p, n = egg_contacts(az, np.array(el))
    g = 9.81 * np.array(g_dir) / np.linalg.norm(g_dir)
    cfg = RigidityForceConfig(mu=0.6, f_max_n=2.0, squeeze_n=0.5)
    w = quasi_static_wrench(mass_kg, g)
    plan = plan_contact_forces(p, np.zeros(3), n, w, cfg)
    C = _constraint_rows(n, cfg)  # the same pyramids, floor and f_max rows: (4, s + 2, 3)
    h = _constraint_bounds(cfg)
    A_ub = np.zeros((4 * len(h), 12))
    for i in range(4):
        A_ub[i * len(h) : (i + 1) * len(h), 3 * i : 3 * i + 3] = C[i]
    # a margin of 1e-6 N on either side keeps the comparison away from ties
    G = grasp_matrix(p, np.zeros(3))
    lp = [
        linprog(
            np.zeros(12), A_ub=A_ub, b_ub=np.tile(h, 4) + d, A_eq=G, b_eq=w, bounds=(None, None)
        )
        for d in (-1e-6, 1e-6)
    ]
    if lp[0].status == 0:
        assert plan.feasible, plan.reason
        assert_plan_holds(plan, p, np.zeros(3), n, w, cfg)
    if lp[1].status == 2:
        assert not plan.feasible
