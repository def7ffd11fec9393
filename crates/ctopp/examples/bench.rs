//! Prints `ctopp::bench::run`'s table: `cargo run --release -p ctopp --example bench -- 101 1001`.
fn main() -> Result<(), ctopp::Error> {
    let mut sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    if sizes.is_empty() {
        sizes = vec![101, 1001, 10001];
    }
    ctopp::bench::run(&sizes, 9, &mut std::io::stdout())?;
    Ok(())
}
