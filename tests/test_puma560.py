"""The dynamics pipeline against the closed-form PUMA 560 model (Armstrong, Khatib & Burdick 1986).

The thesis appendix ("KAWASAKI JS-10 A, B, G matrix") prints AKB's closed form: A(q) in terms of
the constants I1..I23 and the rotor inertias Im1..Im6, and G(q) in terms of g1..g5. With PUMA
geometry in the thesis's own modified-DH frames (:meth:`ArmSpec.puma560`) and the PUMA link table,
our Pinocchio model must reproduce it (reference page, "PUMA 560 check variant").

Notation follows the appendix: s23 = sin(q2 + q3), c23 = cos(q2 + q3), ss23 = s23^2, sc4 = s4 c4, ...
Joint angles are used exactly as our frames define them (same zero, same sign): the closed form's
configuration-dependent terms (I5 s3, I12 c3, g1 c2, g2 s23, ...) only agree under that mapping.

The published constants are rounded to about three significant figures, so every tolerance below
is set just above the error that this rounding produces (the measured maxima are noted beside each).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from js10_env.arm import ArmSpec
from js10_env.model import AnalyticModel

# AKB's constants as printed in the appendix (kg m^2). IC[k] is Ik; IC[0] is unused.
IC = (0.0, 1.43, 1.75, 1.38, 0.69, 0.372, 0.333, 0.298, -0.134, 0.0238, -0.0213, -0.0142, -0.011, -0.00379,
      0.00164, 0.00125, 0.00124, 0.000642, 0.000431, 0.0003, -0.000202, -0.0001, -0.000058, 0.00004)  # fmt: skip
IM = (1.14, 4.71, 0.827, 0.2, 0.179, 0.193)
G1, G2, G3, G4, G5 = -37.2, -8.44, 1.02, 0.249, -0.0282  # N m

N_SAMPLES = 200
SEED = 560


def closed_form_mass(q: np.ndarray) -> np.ndarray:
    """A(q) of the appendix, the full symmetric 6 x 6 matrix."""
    s2, s3, s4, s5 = np.sin(q[1:5])
    c2, c3, c4, c5 = np.cos(q[1:5])
    s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
    ss23, sc23, ss4, ss5, cc4, sc4, sc5 = s23 * s23, s23 * c23, s4 * s4, s5 * s5, c4 * c4, s4 * c4, s5 * c5
    u = c23 * c4 * s5 + s23 * c5  # recurring group
    a = np.zeros((6, 6))
    # A11: the appendix closes the bracket of "2*(I5*c2*s23 + I12*c2*c23)" early, but the stray ")" after
    # the I22 term shows that the factor 2 spans the I15, I16, I18 and I22 terms too, as in AKB 1986.
    # (Read without the factor 2 on those terms, A11's configuration-dependent residual grows from 5e-4 to 3e-3.)
    a[0, 0] = (
        IM[0] + IC[1] + IC[3] * c2 * c2 + IC[7] * ss23 + IC[10] * sc23 + IC[11] * s2 * c2
        + IC[20] * (ss5 * (ss23 * (1 + cc4) - 1) - 2 * sc23 * c4 * s5 * c5)
        + IC[21] * ss23 * cc4
        + 2 * (IC[5] * c2 * s23 + IC[12] * c2 * c23 + IC[15] * u * s23 + IC[16] * c2 * u + IC[18] * s4 * s5 + IC[22] * u * c23)
    )  # fmt: skip
    a[0, 1] = (
        IC[4] * s2 + IC[8] * c23 + IC[9] * c2 + IC[13] * s23 - IC[15] * c23 * s4 * s5 + IC[16] * s2 * s4 * s5
        + IC[18] * (-c23 * c5 + s23 * c4 * s5) + IC[19] * s23 * sc4 + IC[20] * s4 * (c23 * s5 + s23 * c4 * c5) * c5
        + IC[22] * s23 * s4 * s5
    )  # fmt: skip
    a[0, 2] = (
        IC[8] * c23 + IC[13] * s23 - IC[15] * c23 * s4 * s5 + IC[19] * s23 * sc4 + IC[18] * (-c23 * c5 + s23 * c4 * s5)
        + IC[22] * s23 * s4 * s5 + IC[20] * s4 * (c23 * s5 + s23 * c4 * c5) * c5
    )  # fmt: skip
    a[0, 3] = (
        IC[14] * c23 + IC[15] * s23 * c4 * s5 + IC[16] * c2 * c4 * s5 + IC[18] * c23 * s4 * s5
        - IC[20] * (c23 * s5 + s23 * c4 * c5) * s5 + IC[22] * c23 * c4 * s5
    )  # fmt: skip
    a[0, 4] = (
        IC[15] * s23 * s4 * c5 + IC[16] * c2 * s4 * c5 + IC[17] * s23 * s4 + IC[18] * (-c23 * c4 * c5 + s23 * s5)
        + IC[22] * c23 * s4 * c5
    )  # fmt: skip
    a[0, 5] = IC[23] * (c23 * c5 - s23 * c4 * s5)
    wrist = IC[20] * ss4 * ss5 + IC[21] * ss4 + 2 * (IC[15] * c5 + IC[22] * c4 * s5)  # shared by A22, A23, A33
    a[1, 1] = IM[1] + IC[2] + IC[6] + wrist + 2 * (IC[5] * s3 + IC[12] * c3 + IC[16] * (s3 * c5 + c3 * c4 * s5))
    a[1, 2] = IC[5] * s3 + IC[6] + IC[12] * c3 + IC[16] * (s3 * c5 + c3 * c4 * s5) + wrist
    a[1, 3] = -IC[15] * s4 * s5 - IC[16] * s3 * s4 * s5 + IC[20] * s4 * sc5
    a[1, 4] = IC[15] * c4 * c5 + IC[16] * (c3 * s5 + s3 * c4 * c5) + IC[17] * c4 + IC[22] * s5
    a[1, 5] = IC[23] * s4 * s5
    a[2, 2] = IM[2] + IC[6] + wrist
    a[2, 3] = -IC[15] * s4 * s5 + IC[20] * s4 * sc5
    a[2, 4] = IC[15] * c4 * c5 + IC[17] * c4 + IC[22] * s5
    a[2, 5] = IC[23] * s4 * s5
    a[3, 3] = IM[3] + IC[14] - IC[20] * ss5
    a[3, 5] = IC[23] * c5
    a[4, 4] = IM[4] + IC[17]
    a[5, 5] = IM[5] + IC[23]
    return np.triu(a) + np.triu(a, 1).T


def closed_form_gravity(q: np.ndarray) -> np.ndarray:
    """G(q) of the appendix."""
    s2, s4, s5 = math.sin(q[1]), math.sin(q[3]), math.sin(q[4])
    c2, c4, c5 = math.cos(q[1]), math.cos(q[3]), math.cos(q[4])
    s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
    g3 = G2 * s23 + G4 * c23 + G5 * (c23 * c4 * s5 + s23 * c5)
    return np.array([0.0, G1 * c2 + G3 * s2 + g3, g3, -G5 * s23 * s4 * s5, G5 * (c23 * s5 + s23 * c4 * c5), 0.0])


def _samples(spec: ArmSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random q over the full circle of every joint; our A(q) and g(q) at each."""
    qs = np.random.default_rng(SEED).uniform(-math.pi, math.pi, (N_SAMPLES, 6))
    model = AnalyticModel(spec, frame="flange")
    states = [model.update(q, np.zeros(6)) for q in qs]
    return qs, np.array([s.mass_matrix for s in states]), np.array([s.gravity for s in states])


@pytest.fixture(scope="module")
def puma() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return _samples(ArmSpec.puma560())


@pytest.fixture(scope="module")
def closed(puma) -> tuple[np.ndarray, np.ndarray]:
    qs = puma[0]
    return np.array([closed_form_mass(q) for q in qs]), np.array([closed_form_gravity(q) for q in qs])


def test_gravity_matches_closed_form(puma, closed) -> None:
    # Sign mapping: none. Pinocchio's generalized gravity is rnea(q, 0, 0), the joint torque that holds the
    # arm still against gravity, and AKB's G enters Gamma = A qdd + b + G the same way; so g(q) = G(q) term by
    # term, with the same joint zeros and senses (g1 c2 is the upper arm's load, largest at q2 = 0).
    # Comparing with -G instead leaves errors of tens of N m (asserted below), so the mapping is pinned.
    _, _, grav = puma
    err = np.abs(grav - closed[1]).max(axis=0)
    # G2 0.049 (g1 = -37.2 is the link table's -37.23 rounded), G3 0.014 (g2 = -8.44 vs the table's -8.454),
    # G4 and G5 5e-5 (g5 = -0.0282 vs -0.02825). G1 = G6 = 0: joint 1 is vertical, link 6's COM is on z6.
    tol = np.array([1e-9, 0.06, 0.02, 1e-4, 1e-4, 1e-9])
    assert np.all(err <= tol), f"max |g - G| per joint {err}, tolerance {tol}"
    assert np.abs(grav + closed[1]).max() > 10.0


def test_wrist_diagonal_exact(puma, closed) -> None:
    # A44 = Im4 + I14 - I20 ss5, A55 = Im5 + I17, A66 = Im6 + I23: measured 1.6e-7 (A44, A55; the rounding of I14, I17)
    # and 0 (A66).
    mass = puma[1]
    for i in (3, 4, 5):
        err = np.abs(mass[:, i, i] - closed[0][:, i, i]).max()
        assert err < 1e-5, f"A{i + 1}{i + 1}: max error {err:.3g}"


def test_a11_configuration_dependent_part(puma, closed) -> None:
    # Two of A11's published constants disagree with the link table: the constant I1 and the coefficient I3 of
    # c2^2 (a configuration-dependent term, so differencing against a reference q would not remove it). Fit
    # both by least squares; everything else in A11 (I7, I10, I11, I5, I12, I15..I22 terms) must then agree.
    # The fit gives I1 = 1.5535 and I3 = 1.6019 (the reference page: 1.553 and 1.602); residual 4.9e-4.
    qs, mass = puma[0], puma[1]
    diff = mass[:, 0, 0] - closed[0][:, 0, 0]
    basis = np.column_stack([np.ones(len(qs)), np.cos(qs[:, 1]) ** 2])
    coef, *_ = np.linalg.lstsq(basis, diff, rcond=None)
    residual = np.abs(diff - basis @ coef).max()
    i1, i3 = IC[1] + coef[0], IC[3] + coef[1]
    assert residual < 1e-3, f"A11 residual after fitting I1, I3: {residual:.3g}"
    assert abs(i1 - 1.553) < 2e-3 and abs(i3 - 1.602) < 2e-3, f"fitted I1 = {i1:.4f}, I3 = {i3:.4f}"


@pytest.mark.parametrize(("i", "j"), [(1, 1), (2, 2), (1, 2)])
def test_shoulder_elbow_configuration_dependent_part(puma, closed, i, j) -> None:
    # A22, A33 and A23 carry the constant I6 (and A22 also I2), which the link table does not reproduce: our
    # entries sit about 0.019 below the closed form (0.021 for A22). Fit that constant offset (the mean
    # difference); what is left is the configuration-dependent part. Measured residuals: A22 2.8e-4,
    # A33 6e-6, A23 1.4e-4.
    mass = puma[1]
    diff = mass[:, i, j] - closed[0][:, i, j]
    offset = diff.mean()
    residual = np.abs(diff - offset).max()
    assert residual < 1e-3, f"A{i + 1}{j + 1} residual after the constant offset: {residual:.3g}"
    assert -0.025 < offset < -0.015, f"A{i + 1}{j + 1} constant offset {offset:.4f}"


def test_a33_and_a23_share_the_i6_offset(puma, closed) -> None:
    # I6 enters A33 and A23 alone among the constants, so both offsets are the same number (-0.01925).
    diff = puma[1] - closed[0]
    assert abs(diff[:, 2, 2].mean() - diff[:, 1, 2].mean()) < 1e-3


def test_off_diagonal_terms(puma, closed) -> None:
    # Every other off-diagonal entry has no constant term and is compared as is. A12, A13 use the larger,
    # three-digit constants I4, I8, I9, I13 (measured 3.8e-4, 6.5e-5); the rest use I14..I23 (measured 6e-6).
    mass = puma[1]
    for i in range(6):
        for j in range(i + 1, 6):
            if (i, j) == (1, 2):
                continue  # A23, with I6, is checked above
            tol = 1e-3 if i == 0 and j in (1, 2) else 2e-5
            err = np.abs(mass[:, i, j] - closed[0][:, i, j]).max()
            assert err < tol, f"A{i + 1}{j + 1}: max error {err:.3g} (tolerance {tol:g})"


def test_closed_form_detects_geometry_sign_errors() -> None:
    # The comparison is not blind to the frames: flipping a3 on row 4 (-0.0203 -> +0.0203) moves G2 by about
    # 0.5 N m, and flipping d3 (-0.0934 -> +0.0934) moves A12 by about 0.8 kg m^2.
    base = ArmSpec.puma560()

    def flipped(row: int, **kw: float) -> ArmSpec:
        rows = list(base.dh)
        rows[row] = replace(rows[row], **kw)
        return replace(base, dh=tuple(rows))

    qs, _, grav = _samples(flipped(3, a=-base.dh[3].a))
    assert np.abs(grav - [closed_form_gravity(q) for q in qs])[:, 1].max() > 0.3
    qs, mass, _ = _samples(flipped(2, d=-base.dh[2].d))
    assert np.abs(mass[:, 0, 1] - [closed_form_mass(q)[0, 1] for q in qs]).max() > 0.1
