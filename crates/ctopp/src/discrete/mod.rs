//! Layer 2, the discretization: the path and the model sampled on the grid, the limit kinds
//! (one file each under `constraints/`) and the rows they give (formulation §2).

pub mod constraints;
pub mod problem;
pub mod samples;
pub mod third_order;
