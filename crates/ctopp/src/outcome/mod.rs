//! Layer 4, what a solve produces: the objective's terms, the solution, its trajectory
//! sampled at a rate, and its simulation.

pub mod finite_differences;
pub mod objective;
pub mod report;
pub mod simulate;
pub mod solution;
pub mod tool_motion;
pub mod trajectory;
