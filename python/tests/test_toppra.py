"""ctopp against TOPP-RA (toppra) on the same geometry and dynamics; skipped without toppra.

toppra gets ctopp's own joint path (through Problem.path_eval) and ctopp's robot's inverse
dynamics, so the two differ only in the method: the durations must agree within 0.5 % at
N = 1001 (formulation §3's cross-check)."""

import numpy as np
import pytest

import ctopp
from conftest import SEED_TORQUE, seed_problem

ta = pytest.importorskip("toppra")


class CtoppPath(ta.interpolator.AbstractGeometricPath):
    """A ctopp problem's joint path q(s), s ∈ [0, 1], as a toppra geometric path."""

    def __init__(self, problem):
        self.problem = problem

    def __call__(self, path_positions, order=0):
        ss = np.atleast_1d(path_positions)
        out = np.array([self.problem.path_eval(float(s))[order] for s in ss])
        return out if np.ndim(path_positions) else out[0]

    @property
    def dof(self):
        return self.problem.dof

    @property
    def path_interval(self):
        return np.array([0.0, 1.0])


def toppra_duration(problem, robot, torque, points=1001):
    limits = np.column_stack([-np.array(torque), np.array(torque)])
    torque_constraint = ta.constraint.JointTorqueConstraint(
        lambda q, qd, qdd: robot.inverse_dynamics(q, qd, qdd), limits, np.zeros(problem.dof),
        discretization_scheme=ta.constraint.DiscretizationType.Collocation)
    algorithm = ta.algorithm.TOPPRA([torque_constraint], CtoppPath(problem),
                                    gridpoints=np.linspace(0, 1, points), solver_wrapper="seidel")
    sdd, sd, _ = algorithm.compute_parameterization(0.0, 0.0)
    assert sd is not None, "toppra found the problem infeasible"
    ss = np.linspace(0, 1, points)
    return float(np.sum(2 * np.diff(ss) / (sd[:-1] + sd[1:])))


def test_seed_problem_agrees_with_toppra():
    problem = seed_problem(guarantee=False)
    ours = problem.solve().duration
    theirs = toppra_duration(problem, ctopp.Robot.scara(), SEED_TORQUE)
    assert ours == pytest.approx(theirs, rel=1e-4)  # measured: 3e-5
