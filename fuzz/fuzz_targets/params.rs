//! The vehicle-parameter parser: `Params::from_str` (TOML, then
//! validation) on the input as UTF-8 (lossily). A file that validates has
//! its derived quantities computed. `Err` is fine.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use spacearm::params::Params;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(p) = Params::from_str(&text, Path::new("fuzzed/params.toml")) {
        let _ = p.n_joints();
        let _ = p.total_mass();
        let _ = p.revalidate();
    }
});
