"""The seed SCARA's inverse dynamics written out in numpy from formulation §3 (Lagrange form), as an
independent model for ctopp.Robot.from_inverse_dynamics."""

import numpy as np

L1, L2 = 0.3, 0.2
M1, M2, M3, M4 = 2.0, 1.5, 0.3, 0.5
I1, I2, I3, I4 = M1 * L1**2 / 12, M2 * L2**2 / 12, 0.001, 0.0005
G = 9.81

A1 = (M1 / 4 + M2 + M3 + M4) * L1**2 + I1
A2 = (M2 / 4 + M3 + M4) * L2**2 + I2
BETA = (M2 / 2 + M3 + M4) * L1 * L2
I34 = I3 + I4


def mass_matrix(q):
    c2 = np.cos(q[1])
    return np.array([
        [A1 + A2 + I34 + 2 * BETA * c2, A2 + I34 + BETA * c2, I34, 0.0],
        [A2 + I34 + BETA * c2, A2 + I34, I34, 0.0],
        [I34, I34, I34, 0.0],
        [0.0, 0.0, 0.0, M4],
    ])


def inverse_dynamics(q, qd, qdd):
    """τ = M(q) q̈ + C(q, q̇) q̇ + G."""
    s2 = np.sin(q[1])
    coriolis = np.array([
        -BETA * s2 * qd[1] * (2 * qd[0] + qd[1]),
        BETA * s2 * qd[0] ** 2,
        0.0,
        0.0,
    ])
    gravity = np.array([0.0, 0.0, 0.0, M4 * G])
    return mass_matrix(q) @ qdd + coriolis + gravity
