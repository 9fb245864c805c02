//! The column-map parser: `ColumnMap::from_toml_str` on the input (as
//! UTF-8, lossily). A map that validates is then used: its accessors and
//! descriptions are called, and the bytes after the first NUL of the input
//! (if any) are read as a run with it, so that a map the parser accepts but
//! the reader cannot handle is found too. `Err` is fine.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use spacearm::recording::{ColumnMap, parse_run};

fuzz_target!(|data: &[u8]| {
    let (map_bytes, run) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    let text = String::from_utf8_lossy(map_bytes);
    let Ok(map) = ColumnMap::from_toml_str(&text, Path::new("fuzzed/columns.toml")) else {
        return;
    };
    let _ = map.describe_field_counts();
    let _ = map.step_limits().describe();
    for c in map.columns() {
        let _ = c.describe();
        let _ = c.limit_raw();
    }
    if let Some(cmd) = map.command_map() {
        let _ = cmd.describe_modes();
    }
    if let Some(run) = run {
        let _ = parse_run(run, Path::new("fuzzed/run01.txt"), &map);
    }
});
