//! The run reader: one recording's bytes through `parse_run`, with the
//! built-in `Data.txt` map, the SPOT RED map (80/81 comma-separated fields,
//! `[time]` and `[align]` rules) and the example CSV map (header lines, `NA`).
//! Only "no panic, no hang, no huge allocation" is checked: `Err` is fine.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use spacearm::recording::{ColumnMap, parse_run};

fn maps() -> &'static [ColumnMap; 3] {
    static MAPS: OnceLock<[ColumnMap; 3]> = OnceLock::new();
    MAPS.get_or_init(|| {
        let load = |text: &str, name: &str| ColumnMap::from_toml_str(text, Path::new(name)).expect("a shipped map");
        [
            ColumnMap::data_txt(),
            load(
                include_str!("../../params/columns/spot-red.toml"),
                "params/columns/spot-red.toml",
            ),
            load(
                include_str!("../../params/columns/example-csv.toml"),
                "params/columns/example-csv.toml",
            ),
        ]
    })
}

fuzz_target!(|data: &[u8]| {
    for map in maps() {
        let _ = parse_run(data, Path::new("fuzzed/run01.txt"), map);
    }
});
