//! Layer 5, strategies around a solver: sequential convex programming for the `√b` limits,
//! grid refinement, and the guaranteed mode that holds every limit on the samples.

pub mod guarantee;
pub mod refine;
pub mod scp;
pub mod third_order;
