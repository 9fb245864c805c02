//! The effects-file parser: `effects::parse` (vocabulary only),
//! `effects::parse_with_extras` (with `[[extra]]` tables) and
//! `effects::parse_for_run` (checked against a run length), for arms of 2
//! and 3 joints, on the input as UTF-8 (lossily). `Err` is fine.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use spacearm::effects;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let path = Path::new("fuzzed/effects.toml");
    for n in [2, 3] {
        let _ = effects::parse(&text, path, n);
        if let Ok(spec) = effects::parse_with_extras(&text, path, n) {
            for e in &spec.effects {
                let _ = e.id();
                let _ = e.check(n);
            }
        }
    }
    let _ = effects::parse_for_run(&text, path, 2, Some(120));
});
