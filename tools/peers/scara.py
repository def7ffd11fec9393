"""The seed 4-DOF SCARA (RRRP) of docs/formulation.md section 3, and the demo ellipse path.

Written from the formulation (not from ctopp's Rust code) so that the peer fixtures are an
independent cross-check.  Run `python scara.py` to self-test: q', q'' against finite
differences of the IK, FK(IK(x)) = x, tau_3 == 0 on the constant-yaw path, and
m, c, g against the inverse-dynamics identities of formulation §1.

Joint order: theta1, theta2, theta3 (revolute, vertical axes), theta4 (vertical prismatic).
Task coordinates: (x, y, z, phi) = tool position and yaw.
"""
import numpy as np

# ---- default parameters ("the seed SCARA", formulation §3) ----
L1, L2 = 0.3, 0.2
L0 = 0.1
M1, M2, M3, M4 = 2.0, 1.5, 0.3, 0.5
I1 = M1 * L1 ** 2 / 12.0
I2 = M2 * L2 ** 2 / 12.0
I3, I4 = 0.001, 0.0005
GRAV = 9.81
SIGMA = +1  # elbow sign
THETA4_RANGE = (-0.1, 0.2)
TAU_LIM = np.array([8.0, 4.0, 1.0, 15.0])  # symmetric: -TAU_LIM <= tau <= TAU_LIM

A1 = (M1 / 4 + M2 + M3 + M4) * L1 ** 2 + I1
A2 = (M2 / 4 + M3 + M4) * L2 ** 2 + I2
BETA = (M2 / 2 + M3 + M4) * L1 * L2
I34 = I3 + I4

PARAMS = dict(L1=L1, L2=L2, l0=L0, m=[M1, M2, M3, M4], I=[I1, I2, I3, I4], g=GRAV,
              elbow=SIGMA, theta4_range=list(THETA4_RANGE), tau_lim=TAU_LIM.tolist())


# ---- kinematics ----
def fk(th):
    """th: (..., 4) -> (..., 4) task coordinates (x, y, z, phi)."""
    th = np.asarray(th, dtype=float)
    t1, t2, t3, t4 = th[..., 0], th[..., 1], th[..., 2], th[..., 3]
    x = -L1 * np.sin(t1) - L2 * np.sin(t1 + t2)
    y = L1 * np.cos(t1) + L2 * np.cos(t1 + t2)
    z = L0 + t4
    phi = t1 + t2 + t3
    return np.stack([x, y, z, phi], axis=-1)


def ik(X, sigma=SIGMA):
    """X: (..., 4) task coordinates -> (..., 4) joint coordinates (formulation formula)."""
    X = np.asarray(X, dtype=float)
    x, y, z, phi = X[..., 0], X[..., 1], X[..., 2], X[..., 3]
    c2 = (x ** 2 + y ** 2 - L1 ** 2 - L2 ** 2) / (2 * L1 * L2)
    if np.any(np.abs(c2) > 1):
        raise ValueError("unreachable")
    t2 = sigma * np.arccos(c2)
    t1 = np.arctan2(-x, y) - np.arctan2(L2 * np.sin(t2), L1 + L2 * np.cos(t2))
    t3 = phi - t1 - t2
    t4 = z - L0
    return np.stack([t1, t2, t3, t4], axis=-1)


def jac(th):
    """Jacobian d(x,y,z,phi)/d(theta), shape (..., 4, 4)."""
    th = np.asarray(th, dtype=float)
    t1, t2 = th[..., 0], th[..., 1]
    s1, c1 = np.sin(t1), np.cos(t1)
    s12, c12 = np.sin(t1 + t2), np.cos(t1 + t2)
    J = np.zeros(th.shape[:-1] + (4, 4))
    J[..., 0, 0] = -L1 * c1 - L2 * c12
    J[..., 0, 1] = -L2 * c12
    J[..., 1, 0] = -L1 * s1 - L2 * s12
    J[..., 1, 1] = -L2 * s12
    J[..., 2, 3] = 1.0
    J[..., 3, 0] = 1.0
    J[..., 3, 1] = 1.0
    J[..., 3, 2] = 1.0
    return J


def jac_dot(th, thd):
    """dJ/dt along velocity thd (or dJ/ds along q'), shape (..., 4, 4)."""
    th = np.asarray(th, dtype=float)
    thd = np.asarray(thd, dtype=float)
    t1, t2 = th[..., 0], th[..., 1]
    w1 = thd[..., 0]
    w12 = thd[..., 0] + thd[..., 1]
    s1, c1 = np.sin(t1), np.cos(t1)
    s12, c12 = np.sin(t1 + t2), np.cos(t1 + t2)
    Jd = np.zeros(th.shape[:-1] + (4, 4))
    Jd[..., 0, 0] = L1 * s1 * w1 + L2 * s12 * w12
    Jd[..., 0, 1] = L2 * s12 * w12
    Jd[..., 1, 0] = -L1 * c1 * w1 - L2 * c12 * w12
    Jd[..., 1, 1] = -L2 * c12 * w12
    return Jd


# ---- the demo path: vertical ellipse at constant yaw ----
TWO_PI = 2 * np.pi


def path_x(s):
    """Task-space path and its s-derivatives: returns X, X', X'' each (..., 4)."""
    s = np.asarray(s, dtype=float)
    w = TWO_PI
    z0 = np.zeros_like(s)
    X = np.stack([0.35 * np.cos(w * s), 0.3 + z0, 0.1 * np.sin(w * s) + 0.2, z0], axis=-1)
    Xp = np.stack([-0.35 * w * np.sin(w * s), z0, 0.1 * w * np.cos(w * s), z0], axis=-1)
    Xpp = np.stack([-0.35 * w * w * np.cos(w * s), z0, -0.1 * w * w * np.sin(w * s), z0], axis=-1)
    return X, Xp, Xpp


def path_q(s):
    """Exact joint path q(s), q'(s), q''(s) via IK and the Jacobian:
    q' = J^-1 x',  q'' = J^-1 (x'' - Jdot q') with Jdot = dJ/ds along q'."""
    X, Xp, Xpp = path_x(s)
    q = ik(X)
    J = jac(q)
    qp = np.linalg.solve(J, Xp[..., None])[..., 0]
    Jd = jac_dot(q, qp)
    rhs = Xpp - np.einsum("...ij,...j->...i", Jd, qp)
    qpp = np.linalg.solve(J, rhs[..., None])[..., 0]
    return q, qp, qpp


# ---- dynamics ----
def mass_matrix(th):
    th = np.asarray(th, dtype=float)
    c2 = np.cos(th[..., 1])
    M = np.zeros(th.shape[:-1] + (4, 4))
    M[..., 0, 0] = A1 + A2 + I34 + 2 * BETA * c2
    M[..., 0, 1] = A2 + I34 + BETA * c2
    M[..., 1, 0] = M[..., 0, 1]
    M[..., 1, 1] = A2 + I34
    for i in range(3):
        M[..., i, 2] = I34
        M[..., 2, i] = I34
    M[..., 3, 3] = M4
    return M


def coriolis(th, thd):
    """C(th, thd) thd (Coriolis/centrifugal vector)."""
    th = np.asarray(th, dtype=float)
    thd = np.asarray(thd, dtype=float)
    s2 = np.sin(th[..., 1])
    w1, w2 = thd[..., 0], thd[..., 1]
    out = np.zeros(th.shape)
    out[..., 0] = -BETA * s2 * w2 * (2 * w1 + w2)
    out[..., 1] = BETA * s2 * w1 ** 2
    return out


def gravity(th):
    th = np.asarray(th, dtype=float)
    out = np.zeros(th.shape)
    out[..., 3] = M4 * GRAV
    return out


def inv_dyn(th, thd, thdd):
    """tau = M(th) thdd + C(th, thd) thd + G(th); broadcasts over leading axes."""
    return (np.einsum("...ij,...j->...i", mass_matrix(th), np.asarray(thdd, dtype=float))
            + coriolis(th, thd) + gravity(th))


def path_coeffs(s):
    """m(s), c(s), g(s) of formulation §1 (tau = m sdd + c sd^2 + g); each (..., 4)."""
    q, qp, qpp = path_q(s)
    M = mass_matrix(q)
    m = np.einsum("...ij,...j->...i", M, qp)
    c = np.einsum("...ij,...j->...i", M, qpp) + coriolis(q, qp)
    g = gravity(q)
    return m, c, g


def torque_from_b(s_grid, b):
    """Torques at midpoints per formulation §2 for a piecewise-linear b on s_grid.
    Returns (tau (N,4), a (N,), s_mid (N,))."""
    s_grid = np.asarray(s_grid, dtype=float)
    b = np.asarray(b, dtype=float)
    ds = np.diff(s_grid)
    a = (b[1:] - b[:-1]) / (2 * ds)
    smid = 0.5 * (s_grid[1:] + s_grid[:-1])
    m, c, g = path_coeffs(smid)
    bmid = 0.5 * (b[1:] + b[:-1])
    tau = m * a[:, None] + c * bmid[:, None] + g
    return tau, a, smid


def duration_from_b(s_grid, b):
    """T = sum 2 ds / (sqrt b_k + sqrt b_{k+1}) (formulation §2); negative b clipped to 0."""
    r = np.sqrt(np.maximum(np.asarray(b, dtype=float), 0.0))
    ds = np.diff(np.asarray(s_grid, dtype=float))
    return float(np.sum(2 * ds / (r[1:] + r[:-1])))


def interval_times(s_grid, b):
    r = np.sqrt(np.maximum(np.asarray(b, dtype=float), 0.0))
    ds = np.diff(np.asarray(s_grid, dtype=float))
    return 2 * ds / (r[1:] + r[:-1])


def objective_terms(s_grid, b, gamma1, gamma2, tau_bar=TAU_LIM):
    """Exact recomputation of T, energy, variation, objective (formulation §2 formulas)."""
    tau, _, _ = torque_from_b(s_grid, b)
    dt = interval_times(s_grid, b)
    T = float(np.sum(dt))
    E = float(np.sum(dt * np.sum((tau / tau_bar) ** 2, axis=1)))
    V = float(np.sum(np.abs(np.diff(tau, axis=0)) / tau_bar))
    return dict(T=T, energy=E, variation=V, objective=T + gamma1 * E + gamma2 * V,
                max_torque_ratio=(np.max(np.abs(tau), axis=0) / tau_bar).tolist())


# ---- self test ----
def _selftest():
    rng = np.random.default_rng(1)
    s = np.linspace(0, 1, 2001)
    X, Xp, Xpp = path_x(s)
    q, qp, qpp = path_q(s)
    # FK(IK) round trip
    e_fk = np.max(np.abs(fk(q) - X))
    # finite differences of IK (central, h = 1e-5 for q', 1e-4 for q'')
    h = 1e-5
    qp_fd = (ik(path_x(s + h)[0]) - ik(path_x(s - h)[0])) / (2 * h)
    h2 = 1e-4
    qpp_fd = (ik(path_x(s + h2)[0]) - 2 * q + ik(path_x(s - h2)[0])) / h2 ** 2
    e_qp = np.max(np.abs(qp - qp_fd))
    e_qpp = np.max(np.abs(qpp - qpp_fd))
    # FD of q' (analytic) gives q''
    qpp_fd2 = (path_q(s + h)[1] - path_q(s - h)[1]) / (2 * h)
    e_qpp2 = np.max(np.abs(qpp - qpp_fd2))
    # Jacobian vs FD of FK
    th = rng.uniform(-2, 2, size=(50, 4))
    Jfd = np.zeros((50, 4, 4))
    for j in range(4):
        d = np.zeros(4); d[j] = 1e-6
        Jfd[:, :, j] = (fk(th + d) - fk(th - d)) / 2e-6
    e_J = np.max(np.abs(jac(th) - Jfd))
    # C q̇ from the Lagrangian: C qd = Mdot qd - 1/2 d/dq (qd^T M qd)
    thd = rng.normal(size=(50, 4))
    Md = (mass_matrix(th + 1e-6 * thd) - mass_matrix(th - 1e-6 * thd)) / 2e-6
    dKdq = np.zeros((50, 4))
    for j in range(4):
        d = np.zeros(4); d[j] = 1e-6
        Kp = np.einsum("ni,nij,nj->n", thd, mass_matrix(th + d), thd)
        Km = np.einsum("ni,nij,nj->n", thd, mass_matrix(th - d), thd)
        dKdq[:, j] = (Kp - Km) / 2e-6
    Cl = np.einsum("nij,nj->ni", Md, thd) - 0.5 * dKdq
    e_C = np.max(np.abs(Cl - coriolis(th, thd)))
    # m, c, g against the inverse-dynamics identities
    m, c, g = path_coeffs(s)
    z = np.zeros_like(q)
    e_g = np.max(np.abs(g - inv_dyn(q, z, z)))
    e_m = np.max(np.abs(m - (inv_dyn(q, z, qp) - g)))
    e_c = np.max(np.abs(c - (inv_dyn(q, qp, qpp) - g)))
    # constant yaw -> tau3 == 0 for any timing
    e_t3 = max(np.max(np.abs(m[:, 2])), np.max(np.abs(c[:, 2])), np.max(np.abs(g[:, 2])))
    # reachability / theta4 range
    r = np.hypot(X[:, 0], X[:, 1])
    print(f"FK(IK(x)) - x          max abs err = {e_fk:.3e}")
    print(f"Jacobian vs FD         max abs err = {e_J:.3e}")
    print(f"q'  vs FD of IK        max abs err = {e_qp:.3e}   (max |q'| = {np.max(np.abs(qp)):.3f})")
    print(f"q'' vs FD2 of IK       max abs err = {e_qpp:.3e}   (max |q''| = {np.max(np.abs(qpp)):.3f})")
    print(f"q'' vs FD of q'        max abs err = {e_qpp2:.3e}")
    print(f"C(q,qd)qd vs Lagrange  max abs err = {e_C:.3e}")
    print(f"m,c,g vs ID identities max abs err = {max(e_g, e_m, e_c):.3e}")
    print(f"tau3 coefficients      max abs     = {e_t3:.3e}")
    print(f"radius range [{r.min():.4f}, {r.max():.4f}], theta4 range "
          f"[{q[:, 3].min():.3f}, {q[:, 3].max():.3f}]")
    assert e_fk < 1e-12 and e_J < 1e-8 and e_C < 1e-7
    assert e_qp < 1e-7 and e_qpp < 1e-4 and e_qpp2 < 1e-6
    assert max(e_g, e_m, e_c) < 1e-12 and e_t3 < 1e-12
    assert THETA4_RANGE[0] - 1e-12 <= q[:, 3].min() and q[:, 3].max() <= THETA4_RANGE[1] + 1e-12
    print("scara.py self-test OK")


if __name__ == "__main__":
    _selftest()
