//! The fuzz targets of `fuzz/` (cargo-fuzz; `scripts/fuzz.sh`), kept
//! honest from `cargo test`: every input a fuzzer run finds to crash, hang
//! or allocate without bound is to be fed here exactly as minimised, and
//! must give a clear error, not a panic; and the committed seed corpus (`fuzz/seeds/`) must
//! stay what it claims to be, inputs the parsers accept, so that a later
//! change of a format cannot quietly leave the fuzzer mutating only
//! rejected text.

use std::path::{Path, PathBuf};

use spacearm::effects;
use spacearm::params::Params;
use spacearm::recording::{ColumnMap, parse_run};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn seed(target: &str, name: &str) -> Vec<u8> {
    let p = repo(&format!("fuzz/seeds/{target}/{name}"));
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn seed_text(target: &str, name: &str) -> String {
    String::from_utf8(seed(target, name)).expect("a seed is UTF-8")
}

fn shipped_map(name: &str) -> ColumnMap {
    ColumnMap::load(&repo(&format!("params/columns/{name}"))).expect("a shipped map loads")
}

/// Every seed file of `target`, so that a seed added without a check here fails.
fn seed_names(target: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(repo(&format!("fuzz/seeds/{target}")))
        .expect("the seed folder")
        .map(|e| e.expect("an entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn the_reader_seeds_are_runs_their_maps_read() {
    let cases = [
        ("data-txt-1dof-run01-head130.txt", ColumnMap::data_txt()),
        ("data-txt-2dof-run01-head125.txt", ColumnMap::data_txt()),
        ("data-txt-thruster-head120.txt", ColumnMap::data_txt()),
        ("example-csv-110.csv", shipped_map("example-csv.toml")),
        ("spot-80-ExpLog3-lines100-227", shipped_map("spot-red.toml")),
        ("spot-81-ExpLog4-head120", shipped_map("spot-red.toml")),
    ];
    let mut names: Vec<String> = cases.iter().map(|c| c.0.to_string()).collect();
    names.sort();
    assert_eq!(names, seed_names("reader"));
    for (name, map) in &cases {
        let bytes = seed("reader", name);
        assert!(bytes.len() <= 65536, "{name}: longer than the fuzzer's -max_len");
        let rec = parse_run(&bytes, Path::new(name), map).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(rec.len() > 20, "{name}: {} lines", rec.len());
    }
}

#[test]
fn the_column_map_seeds_are_maps_and_runs_they_read() {
    for name in seed_names("columns") {
        let bytes = seed("columns", &name);
        assert!(bytes.len() <= 65536, "{name}: longer than the fuzzer's -max_len");
        let (map_bytes, run) = match bytes.iter().position(|&b| b == 0) {
            Some(i) => (&bytes[..i], Some(&bytes[i + 1..])),
            None => (&bytes[..], None),
        };
        let text = std::str::from_utf8(map_bytes).expect("UTF-8");
        let map = ColumnMap::from_toml_str(text, Path::new(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        if let Some(run) = run {
            parse_run(run, Path::new(&name), &map).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

#[test]
fn the_params_seeds_are_valid_vehicles() {
    assert_eq!(seed_names("params"), ["abv.toml", "spot-red.toml"]);
    for name in seed_names("params") {
        Params::from_str(&seed_text("params", &name), Path::new(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn the_effects_seeds_parse_or_fail_as_meant() {
    assert_eq!(
        seed_names("effects"),
        [
            "bad-type.toml",
            "effect-and-extras.toml",
            "every-effect.toml",
            "extras-example.toml",
            "thesis-suspected.toml"
        ]
    );
    let p = Path::new("seed.toml");
    let every = effects::parse(&seed_text("effects", "every-effect.toml"), p, 2).expect("every effect");
    assert_eq!(every.len(), 13);
    effects::parse(&seed_text("effects", "thesis-suspected.toml"), p, 2).expect("thesis-suspected");
    for name in ["effect-and-extras.toml", "extras-example.toml"] {
        let spec =
            effects::parse_with_extras(&seed_text("effects", name), p, 2).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!spec.extras.is_empty(), "{name}");
    }
    // The one seed that is meant to fail: a parameter of the wrong type.
    let e = effects::parse(&seed_text("effects", "bad-type.toml"), p, 2).unwrap_err();
    assert!(e.to_string().contains("line 10"), "{e}");
}
