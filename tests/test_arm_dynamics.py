"""Rigid-body dynamics and kinematics of firmware_sim.arm / firmware_sim.stanford."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from firmware_sim import stanford as S
from firmware_sim.arm import Link, SerialArm, combine_bodies, cube_inertia
from helpers import examples

SETTINGS = settings(max_examples=examples(40), deadline=None)
ANGLE = st.floats(-np.pi, np.pi, allow_nan=False)


def spatial_3r() -> SerialArm:
    """A generic non-planar arm with offsets, twists and full inertia tensors."""
    def inertia(a: float, b: float, c: float) -> np.ndarray:
        p = 0.2 * min(a, b, c)
        return np.array([[a, p, -0.5 * p], [p, b, 0.2 * p], [-0.5 * p, 0.2 * p, c]])

    links = [
        Link("R", 0.1, 0.3, 0.05, np.pi / 2, 3.0, (0.02, -0.1, 0.03), inertia(0.06, 0.05, 0.04)),
        Link("R", -0.2, 0.05, 0.45, 0.3, 2.0, (-0.2, 0.01, 0.02), inertia(0.01, 0.05, 0.05)),
        Link("R", 0.0, 0.02, 0.35, -np.pi / 3, 1.2, (-0.15, 0.0, 0.01), inertia(0.008, 0.02, 0.02)),
    ]
    return SerialArm(links, name="spatial3r")


ARMS = {
    "stanford_origin": S.stanford_arm(),
    "stanford_com": S.stanford_arm(inertia_ref="com", d2=S.D2_CLASSIC, tool_offset=0.05),
    "spatial3r": spatial_3r(),
}
config = st.tuples(ANGLE, st.floats(0.05, np.pi - 0.05), st.floats(0.1, 1.3))
vel = arrays(float, 3, elements=st.floats(-3, 3))


def qfor(name: str, c: tuple[float, float, float]) -> np.ndarray:
    q = np.array(c, float)
    if name == "spatial3r":
        q[2] = q[2] * 2.0 - 1.0
    return q


@pytest.mark.parametrize("name", list(ARMS))
@SETTINGS
@given(c=config)
def test_mass_matrix_symmetric_positive_definite(name: str, c) -> None:
    arm = ARMS[name]
    mass = arm.mass_matrix(qfor(name, c))
    np.testing.assert_allclose(mass, mass.T, atol=1e-12)
    assert np.linalg.eigvalsh(mass).min() > 1e-6


@pytest.mark.parametrize("name", list(ARMS))
@SETTINGS
@given(c=config, qd=vel, tau=arrays(float, 3, elements=st.floats(-50, 50)))
def test_forward_dynamics_inverts_rne(name: str, c, qd, tau) -> None:
    arm = ARMS[name]
    q = qfor(name, c)
    qdd = arm.forward_dynamics(q, qd, tau)
    np.testing.assert_allclose(arm.rne(q, qd, qdd), tau, atol=1e-9 * (1 + np.abs(tau).max()))


@pytest.mark.parametrize("name", list(ARMS))
@SETTINGS
@given(c=config, qd=vel)
def test_bdot_minus_2c_is_skew_and_c_matches_rnea(name: str, c, qd) -> None:
    arm = ARMS[name]
    q = qfor(name, c)
    h = 1e-6
    bdot = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
    cor = arm.coriolis(q, qd)
    skew = bdot - 2 * cor
    scale = 1.0 + np.abs(bdot).max()
    np.testing.assert_allclose(skew + skew.T, 0.0, atol=1e-6 * scale)
    np.testing.assert_allclose(cor @ qd, arm.coriolis_vector(q, qd), atol=1e-10 * scale)


@pytest.mark.parametrize("name", list(ARMS))
@SETTINGS
@given(c=config)
def test_gravity_is_gradient_of_potential(name: str, c) -> None:
    arm = ARMS[name]
    q = qfor(name, c)
    h = 1e-6
    qs = q + h * np.eye(3)[:, None, :] * np.array([1, -1])[None, :, None]  # (k, ±, n)
    pe = arm.potential_energy(qs)
    grad = (pe[:, 0] - pe[:, 1]) / (2 * h)
    np.testing.assert_allclose(arm.gravity(q), grad, atol=1e-6 * (1 + np.abs(grad).max()))


@pytest.mark.parametrize("name", list(ARMS))
@SETTINGS
@given(c=config, qd=vel)
def test_kinetic_energy_matches_mass_matrix(name: str, c, qd) -> None:
    arm = ARMS[name]
    q = qfor(name, c)
    np.testing.assert_allclose(arm.kinetic_energy(q, qd), 0.5 * qd @ arm.mass_matrix(q) @ qd, rtol=1e-12, atol=1e-12)


def test_two_link_planar_matches_closed_form_lagrangian() -> None:
    m1, m2, l1, l2, lc1, lc2, i1, i2, g = 1.7, 0.9, 0.6, 0.45, 0.25, 0.2, 0.05, 0.02, 9.81
    links = [
        Link("R", a=l1, mass=m1, com=(lc1 - l1, 0, 0), inertia=(0.01, 0.045, i1)),
        Link("R", a=l2, mass=m2, com=(lc2 - l2, 0, 0), inertia=(0.005, 0.017, i2)),
    ]
    arm = SerialArm(links, gravity=(0.0, -g, 0.0))
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-2, 2, (50, 2)) for _ in range(3))
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    b11 = m1 * lc1**2 + i1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i2
    b12 = m2 * (lc2**2 + l1 * lc2 * c2) + i2
    b22 = m2 * lc2**2 + i2
    hh = -m2 * l1 * lc2 * s2
    g1 = (m1 * lc1 + m2 * l1) * g * np.cos(q[:, 0]) + m2 * lc2 * g * np.cos(q[:, 0] + q[:, 1])
    g2 = m2 * lc2 * g * np.cos(q[:, 0] + q[:, 1])
    tau1 = b11 * qdd[:, 0] + b12 * qdd[:, 1] + hh * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2) + g1
    tau2 = b12 * qdd[:, 0] + b22 * qdd[:, 1] - hh * qd[:, 0] ** 2 + g2
    np.testing.assert_allclose(arm.rne(q, qd, qdd), np.stack([tau1, tau2], -1), rtol=1e-12, atol=1e-12)
    cor = arm.coriolis(q, qd)  # Christoffel form of the textbook: C = [[h qd2, h(qd1+qd2)], [-h qd1, 0]]
    expect = np.stack([np.stack([hh * qd[:, 1], hh * (qd[:, 0] + qd[:, 1])], -1),
                       np.stack([-hh * qd[:, 0], 0 * hh], -1)], -2)
    np.testing.assert_allclose(cor, expect, atol=1e-12)


def test_batched_shapes_and_leading_axes() -> None:
    arm = ARMS["stanford_origin"]
    q = np.zeros((4, 5, 3)) + [0.3, 1.0, 0.8]
    assert arm.rne(q, q, q).shape == (4, 5, 3)
    assert arm.mass_matrix(q).shape == (4, 5, 3, 3)
    assert arm.coriolis(q, q).shape == (4, 5, 3, 3)
    assert arm.jacobian(q).shape == (4, 5, 3, 3)
    assert arm.forward_dynamics(q, q, q).shape == (4, 5, 3)
    np.testing.assert_array_equal(arm.rne(q, q, q)[2, 3], arm.rne(q[2, 3], q[2, 3], q[2, 3]))


@pytest.mark.parametrize("name", list(ARMS))
@SETTINGS
@given(c=config, qd=vel)
def test_jacobian_and_jdot_qd_match_finite_differences(name: str, c, qd) -> None:
    arm = ARMS[name]
    q = qfor(name, c)
    h = 1e-6
    jac_fd = np.stack([(arm.fkine(q + h * e) - arm.fkine(q - h * e)) / (2 * h) for e in np.eye(3)], -1)
    np.testing.assert_allclose(arm.jacobian(q), jac_fd, atol=1e-7)
    jdot_fd = (arm.jacobian(q + h * qd) - arm.jacobian(q - h * qd)) / (2 * h) @ qd
    np.testing.assert_allclose(arm.jacobian_dot_qd(q, qd), jdot_fd, atol=1e-6 * (1 + np.abs(jdot_fd).max()))


@SETTINGS
@given(c=config)
def test_stanford_closed_form_fkine_matches_dh(c) -> None:
    for d2, tool in ((S.D2_THESIS, 0.0), (S.D2_CLASSIC, 0.05)):
        arm = S.stanford_arm(d2=d2, tool_offset=tool)
        np.testing.assert_allclose(arm.fkine(np.array(c)), S.fkine(np.array(c), d2, tool), atol=1e-12)


points = arrays(float, 3, elements=st.floats(-1.3, 1.3)).filter(lambda p: np.hypot(p[0], p[1]) > S.D2_CLASSIC + 0.02)


@SETTINGS
@given(p=points)
def test_ikine_round_trip(p) -> None:
    for arm in (S.stanford_arm(), S.stanford_arm(d2=S.D2_CLASSIC, tool_offset=0.1)):
        q = S.ikine(p, arm)
        np.testing.assert_allclose(arm.fkine(q), p, atol=1e-10)
        assert 0.0 <= q[1] <= np.pi and -np.pi <= q[0] <= np.pi


def test_ikine_unreachable_names_the_point() -> None:
    with pytest.raises(ValueError, match=r"\(0\.01, 0\.02, 0\.5\).*singular cylinder"):
        S.ikine(np.array([[1.0, 0.0, 0.0], [0.01, 0.02, 0.5]]), S.stanford_arm())
    with pytest.raises(ValueError, match="trailing dimension 3"):
        S.ikine([1.0, 2.0])


def test_ikine_continuous_path_has_no_jumps() -> None:
    ang = np.linspace(0, 4 * np.pi, 400)
    p = np.stack([0.8 * np.cos(ang), 0.8 * np.sin(ang), 0.2 + 0 * ang], -1)
    q = S.ikine(p, S.stanford_arm(), continuous=True)
    assert np.abs(np.diff(q[:, 0])).max() < 0.1
    np.testing.assert_allclose(S.stanford_arm().fkine(q), p, atol=1e-10)


@pytest.mark.parametrize(
    "p0, p1, q3_range",
    [((0.0, -0.5, -0.5), (0.325, 0.4, 0.5), (0.137, 0.711)), ((0.1, -0.5, -0.5), (1.1, 0.1, 0.0), (0.612, 1.10))],
)
def test_thesis_lines_reachable_within_default_stroke(p0, p1, q3_range, recwarn) -> None:
    arm = S.stanford_arm()
    s = np.linspace(0, 1, 2001)[:, None]
    path = np.asarray(p0) + s * (np.asarray(p1) - np.asarray(p0))
    q = S.ikine(path, arm, continuous=True)
    np.testing.assert_allclose(arm.fkine(q), path, atol=1e-10)
    assert q[:, 2].min() == pytest.approx(q3_range[0], abs=2e-3)
    assert q[:, 2].max() == pytest.approx(q3_range[1], abs=2e-3)
    assert not S.check_limits(q, arm).any()
    assert not [w for w in recwarn if issubclass(w.category, S.JointLimitWarning)]


def test_check_limits_warns_without_clipping() -> None:
    arm = S.stanford_arm()
    q = np.array([[0.0, 1.0, 0.05], [0.0, 1.0, 0.5]])
    with pytest.warns(S.JointLimitWarning, match="q3"):
        mask = S.check_limits(q, arm)
    np.testing.assert_array_equal(mask, [[False, False, True], [False, False, False]])
    assert q[0, 2] == 0.05


def test_thesis_inertia_figures() -> None:
    """d31 = -0.428 kg·m at q2 = 90° (5.4.1) and d11 ≈ 1.8 → 2.7 kg·m² (5.4.2): see decisions.md."""
    arm = S.stanford_arm()
    q = np.array([[0.0, np.pi / 2, 0.3], [0.0, np.pi / 2, 1.27], [0.0, np.pi / 4, 1.27]])
    mass = arm.mass_matrix(q)
    np.testing.assert_allclose(mass[:2, 2, 0], -0.428, atol=1e-12)
    assert mass[2, 0, 0] == pytest.approx(1.578, abs=2e-3)
    assert mass[1, 0, 0] == pytest.approx(2.807, abs=2e-3)
    classic = S.stanford_arm(d2=S.D2_CLASSIC).mass_matrix(q[0])
    assert classic[2, 0] == pytest.approx(-4.25 * 0.154)
    com_read = S.stanford_arm(inertia_ref="com").mass_matrix(q[1:])
    assert com_read[0, 0, 0] == pytest.approx(4.716, abs=2e-3)


def test_inertia_reference_parallel_axis() -> None:
    lk = dict(joint="R", alpha=0.4, a=0.2, mass=3.0, com=(0.1, -0.2, 0.3))
    i_com = np.array([[0.05, 0.01, 0.0], [0.01, 0.04, 0.002], [0.0, 0.002, 0.03]])
    c = np.array(lk["com"])
    i_origin = i_com + 3.0 * (c @ c * np.eye(3) - np.outer(c, c))
    a1 = SerialArm([Link(**lk, inertia=i_com)], inertia_ref="com")
    a2 = SerialArm([Link(**lk, inertia=i_origin)], inertia_ref="origin")
    np.testing.assert_allclose(a1.inertias_com[0], a2.inertias_com[0], atol=1e-15)
    with pytest.raises(ValueError, match="negative principal moment|triangle"):
        SerialArm([Link(**lk, inertia=i_com)], inertia_ref="origin")  # i_com read as origin: unphysical


def test_payload_cube_and_batched_payload() -> None:
    arm = S.stanford_arm()
    loaded = S.stanford_cube_payload(arm)
    assert loaded.masses[2] == pytest.approx(4.25 + 5.4)
    q = np.array([0.3, np.pi / 2, 1.1])
    # extra gravity torque on joint 2 from a 5.4 kg point at the tip, horizontal boom: m g L
    dg = loaded.gravity(q) - arm.gravity(q)
    assert dg[1] == pytest.approx(-5.4 * 9.81 * 1.1, rel=1e-12)
    np.testing.assert_allclose(cube_inertia(5.4, 0.1), np.eye(3) * 0.009)
    batched = S.stanford_cube_payload(arm, mass=np.array([0.0, 5.4]))
    qq = np.stack([q, q])
    out = batched.rne(qq, qq, qq)
    np.testing.assert_allclose(out[0], arm.rne(q, q, q), atol=1e-12)
    np.testing.assert_allclose(out[1], loaded.rne(q, q, q), atol=1e-12)
    mass_b, bias_b = batched.dynamics_terms(qq, qq)
    np.testing.assert_allclose(mass_b[1], loaded.mass_matrix(q), atol=1e-12)
    np.testing.assert_allclose(batched.coriolis(qq, qq)[1], loaded.coriolis(q, q), atol=1e-9)
    m, com, _ = combine_bodies(1.0, (0, 0, 0), np.zeros(3), 3.0, (0, 0, 1.0), np.zeros(3))
    assert m == 4.0 and com[2] == 0.75


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(joint="X"), "joint type"),
        (dict(qlim=(1.0, 0.0)), "qlim"),
        (dict(a=np.nan), "finite"),
    ],
)
def test_link_validation(kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        Link(**kwargs)


def test_shape_validation_names_the_argument() -> None:
    arm = S.stanford_arm()
    with pytest.raises(ValueError, match=r"qd must have trailing dimension n=3, got shape \(2,\)"):
        arm.rne(np.zeros(3), np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="inertia_ref"):
        SerialArm([Link()], inertia_ref="centre")


def test_rne_gravity_is_a_vector_as_in_the_robotics_toolbox() -> None:
    arm = S.stanford_arm()
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.normal(size=(3, 3))
    full = arm.rne(q, qd, qdd)
    np.testing.assert_allclose(arm.rne(q, qd, qdd, gravity=arm.gravity_vector), full, rtol=0, atol=0)
    no_g = arm.rne(q, qd, qdd, gravity=[0.0, 0.0, 0.0])
    # tau = B qdd + C qd + g(q): the difference is the gravity torque, linear in the gravity vector
    np.testing.assert_allclose(full - no_g, arm.rne(q, 0 * qd, 0 * qdd), atol=1e-12)
    np.testing.assert_allclose(arm.rne(q, 0 * qd, 0 * qdd, gravity=2 * arm.gravity_vector),
                               2 * (full - no_g), atol=1e-12)
    with pytest.raises(ValueError, match="gravity must be a finite 3-vector"):
        arm.rne(q, qd, qdd, gravity=False)
