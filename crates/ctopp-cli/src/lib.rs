//! The command-line front end of ctopp as a library: the problem-file schema, the output
//! writers and plots, and the `bench` report (the `ctopp` binary is a thin `main.rs`).

pub mod bench;
pub mod example;
pub mod meshes;
pub mod output;
pub mod plots;
pub mod problem_file;
pub mod report;
pub mod report_figures;
pub mod robot_view;
pub mod units;
