//! Layer 3, the solvers behind one interface, [`Solver`]: each turns a
//! [`DiscreteProblem`](crate::discrete::problem::DiscreteProblem) (samples, rows, objective)
//! into a [`Profile`](profile::Profile) with a [`SolverReport`]. [`fallback`] holds every fallback
//! between them.

pub mod budget;
pub mod check;
pub mod clarabel;
pub mod fallback;
pub mod interface;
pub mod ipm;
pub mod profile;
pub mod quadrature;
pub mod reach;
pub mod settings;
pub mod socp;
pub mod third_order;
pub mod third_order_ipm;
pub mod working_set;

pub use clarabel::Clarabel;
pub use fallback::{Auto, Ipm, AUTO_MAX_GAP};
pub use interface::{Certificate, SolveStatus, Solver, SolverReport};
pub use reach::Reachability;
pub use settings::{SolverChoice, SolverSettings};
