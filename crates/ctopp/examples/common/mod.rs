//! Timing helpers shared by the examples (one median for all of them).

use std::time::Instant;

/// Median of `values` (sorted in place): the middle value, or the mean of the two middle ones;
/// `NaN` when empty.
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => values[n / 2],
        _ => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

/// Median wall time (s) of `repeats` calls (at least one) and the last call's value.
#[allow(dead_code)] // not every example times closures
pub fn timed<T>(
    repeats: usize,
    f: impl FnMut() -> Result<T, Box<dyn std::error::Error>>,
) -> Result<(f64, T), Box<dyn std::error::Error>> {
    let (median, _, last) = timed_min(repeats, f)?;
    Ok((median, last))
}

/// Median and minimum wall time (s) of `repeats` calls (at least one) and the last call's value.
#[allow(dead_code)] // not every example needs the minimum
pub fn timed_min<T>(
    repeats: usize,
    mut f: impl FnMut() -> Result<T, Box<dyn std::error::Error>>,
) -> Result<(f64, f64, T), Box<dyn std::error::Error>> {
    let mut times = Vec::with_capacity(repeats.max(1));
    let started = Instant::now();
    let mut last = f()?;
    times.push(started.elapsed().as_secs_f64());
    for _ in 1..repeats {
        let started = Instant::now();
        last = f()?;
        times.push(started.elapsed().as_secs_f64());
    }
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((median(&mut times), min, last))
}
