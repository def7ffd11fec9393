//! No code: see `Cargo.toml` (one feature set for the workspace's shared dependencies).
