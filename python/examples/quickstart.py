"""The README's Python quick start: the seed SCARA and a UR5 spline, sampled at 1 kHz."""
import pathlib
import numpy as np
import ctopp

robot = ctopp.Robot.scara()                                  # formulation §3's seed SCARA
path = ctopp.ToolPath.ellipse(center=[0, .3, .2], u=[.35, 0, 0], v=[0, 0, .1])
sol = ctopp.Problem(robot, path, torque=[8, 4, 1, 15]).solve()
traj = sol.sample(rate_hz=1000.0)                            # t (n,), q, qd, qdd, tau (n, 4)
print(f"SCARA: {sol.duration:.6f} s, {sol.status}, {len(traj)} samples")

urdf = pathlib.Path(__file__).resolve().parents[2] / "examples" / "urdf" / "ur5.urdf"
ur5 = ctopp.Robot.urdf(urdf, base_link="base_link", tip_link="tool0")
spline = ctopp.JointSpline(np.array([[0, -1.2, 1.0, 0, 0, 0], [0.5, -1.0, 0.8, 0.2, 0.1, 0],
                                     [0.9, -0.6, 0.4, 0.5, 0.3, 0.2]]), ends="clamped")
sol = ctopp.Problem(ur5, spline).solve()                     # the URDF's effort and velocity limits
traj = sol.sample(rate_hz=1000.0)
print(f"UR5: {sol.duration:.6f} s, max |tau|/limit {max(sol.summary['max_torque_ratio']):.4f}")
sol.write("ur5-out", plots=False)                           # the CLI's trajectory.csv, summary.json…
