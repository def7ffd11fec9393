//! Fuzzes the problem-file parser: any text must give a problem or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = ctopp_cli::problem_file::parse(text, std::path::Path::new("."));
    }
});
