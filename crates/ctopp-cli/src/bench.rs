//! `ctopp bench`: the library's pipeline timing ([`ctopp::bench::run`]) on the demo problem.

use std::io::Write;

use anyhow::Result;

/// Prints one row per grid size: path evaluation, build, reachability, SOCP time-only and
/// time + energy medians, peak memory, and the growth exponents.
pub fn run(sizes: &[usize], repeats: usize) -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "demo problem (seed SCARA ellipse), medians over {repeats} runs"
    )?;
    ctopp::bench::run(sizes, repeats.max(1), &mut out)?;
    Ok(())
}
