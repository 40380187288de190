"""Quaternion identities of seed notes G1 (scalar-first Hamilton, passive)."""

from __future__ import annotations

import numpy as np
import pytest

from ground_sim import quaternion as quat

RNG = np.random.default_rng(7)


def _rand_q() -> np.ndarray:
    return quat.canonical(RNG.normal(size=4))


@pytest.mark.parametrize("k", range(20))
def test_composition_reverses_dcm_order(k: int) -> None:
    a, b = _rand_q(), _rand_q()
    assert np.allclose(quat.dcm(quat.mul(a, b)), quat.dcm(b) @ quat.dcm(a), atol=1e-14)


def test_dcm_is_the_passive_sandwich_and_orthonormal() -> None:
    for _ in range(20):
        q, vec = _rand_q(), RNG.normal(size=3)
        r = quat.dcm(q)
        assert np.allclose(r @ vec, quat.rotate(q, vec), atol=1e-14)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
        assert np.allclose(quat.from_dcm(r), q, atol=1e-13)


def test_frame_rotation_sense() -> None:
    # Frame B rotated +90 deg about z of A: A's x axis has B components [0, -1, 0].
    q_ba = quat.axis_rotation(2, np.pi / 2)
    assert np.allclose(quat.dcm(q_ba) @ [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], atol=1e-15)


def test_relative_quaternion_and_canonical_sign() -> None:
    q_tl, q_cl = _rand_q(), _rand_q()
    q_ct = quat.canonical(quat.mul(quat.conj(q_tl), q_cl))
    assert np.allclose(quat.dcm(q_ct), quat.dcm(q_cl) @ quat.dcm(q_tl).T, atol=1e-14)
    assert np.allclose(quat.mul(q_tl, q_ct), q_cl, atol=1e-14) or np.allclose(quat.mul(q_tl, q_ct), -q_cl, atol=1e-14)
    assert quat.canonical(-q_cl)[0] >= 0.0
    assert np.allclose(quat.canonical(-q_cl), q_cl)


def test_kinematics_forms_agree_and_match_constant_rate_solution() -> None:
    q0, w = _rand_q(), np.array([0.3, -0.2, 0.5])
    d = quat.derivative(q0, w)
    assert np.allclose(d, 0.5 * quat.xi_matrix(q0) @ w, atol=1e-15)
    assert np.allclose(d, 0.5 * quat.omega_matrix(w) @ q0, atol=1e-15)
    # constant body rate: q(t) = q0 ⊗ exp(ω t / 2); central difference of the exact solution
    h = 1e-5
    qp = quat.mul(q0, quat.from_rotvec(w * h))
    qm = quat.mul(q0, quat.from_rotvec(-w * h))
    assert np.allclose((qp - qm) / (2 * h), d, atol=1e-10)
    # and ω in X components: the DCM rate obeys Ṙ = -[ω]× R
    rp, rm = quat.dcm(qp), quat.dcm(qm)
    rdot = (rp - rm) / (2 * h)
    wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    assert np.allclose(rdot, -wx @ quat.dcm(q0), atol=1e-9)


def test_rotvec_round_trip_and_angle() -> None:
    phi = np.array([0.1, -0.4, 0.25])
    q = quat.from_rotvec(phi)
    assert np.allclose(quat.to_rotvec(q), phi, atol=1e-14)
    assert quat.angle(q) == pytest.approx(float(np.linalg.norm(phi)), abs=1e-14)


def test_canonical_rejects_zero() -> None:
    with pytest.raises(ValueError):
        quat.canonical([0.0, 0.0, 0.0, 0.0])
