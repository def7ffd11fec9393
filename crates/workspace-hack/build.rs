//! Cargo applies `[build-dependencies]` (and so their features) only to a crate with a build
//! script; this one does nothing.
fn main() {}
