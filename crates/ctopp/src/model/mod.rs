//! Layer 1, what the user describes: the robot, the path, and the problem (limits,
//! objective, boundary speeds, grid) that ties them together (formulation §1).

pub mod boundary;
pub mod demo;
pub mod grid;
pub mod path;
pub mod problem;
pub mod robot;
