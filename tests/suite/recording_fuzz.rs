//! Property test: `parse_run` never panics, whatever the bytes, and either
//! returns a consistent recording or an error that names the file.

use std::path::Path;

use proptest::prelude::*;
use spacearm::recording::{COMMAND_LINE, ColumnMap, Recording, RecordingError, parse_run};

const FILE: &str = "fuzzed/run07.txt";

/// A valid 110-line `Data.txt` text with a dropout on line 4.
fn valid_data_txt() -> String {
    let mut s = String::new();
    for i in 0..110 {
        let t = 50.0 + 0.0101 * i as f64;
        let pose = if i == 3 {
            "NaN\tNaN\tNaN".to_string()
        } else {
            format!("{}\t{}\t{}", -126.3 + 0.1 * i as f64, 169.2, -0.19)
        };
        s.push_str(&format!(
            "{t}\t{pose}\t-0.55\t1.5e-06\t-1.3e-07\t0.0\t1.44\t1.64\t0.0\t0.0\t{}\t-0.2\n",
            0.01 * i as f64
        ));
    }
    s
}

/// A valid 110-line text for the example CSV map (3 joints, header, NA).
fn valid_csv() -> String {
    let mut s = String::from("t_ms,frame,x,y,th,gyro,ax,ay,f,q1,q2,q3,i1,i2,i3,temp\n");
    for i in 0..110 {
        let pose = if i == 7 {
            "NA,NA,NA".to_string()
        } else {
            "0.25,-0.5,90".to_string()
        };
        s.push_str(&format!(
            "{},{i},{pose},18,100,-50,0.383,45,-30,10,250,-900,12.5,23.5\n",
            1000 + 10 * i
        ));
    }
    s
}

fn csv_map() -> ColumnMap {
    ColumnMap::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("params/columns/example-csv.toml")).unwrap()
}

/// The `Data.txt` layout with semicolons, an empty missing-value marker and
/// three header lines, to exercise the other code paths.
fn semicolon_map() -> ColumnMap {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("params/columns/data-txt.toml"))
        .unwrap()
        .replace("delimiter = \"tab\"", "delimiter = \"semicolon\"")
        .replace("header_lines = 0", "header_lines = 3")
        .replace("missing = \"NaN\"", "missing = \"\"");
    ColumnMap::from_toml_str(&text, Path::new("semicolon.toml")).unwrap()
}

/// The `Data.txt` layout with any run of white space between fields.
fn whitespace_map() -> ColumnMap {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("params/columns/data-txt.toml"))
        .unwrap()
        .replace("delimiter = \"tab\"", "delimiter = \"whitespace\"");
    ColumnMap::from_toml_str(&text, Path::new("whitespace.toml")).unwrap()
}

/// The property: no panic (checked by proptest), and a consistent result.
fn check(bytes: &[u8], map: &ColumnMap) -> Result<(), TestCaseError> {
    match parse_run(bytes, Path::new(FILE), map) {
        Ok(rec) => check_recording(&rec, map),
        Err(e) => check_error(&e),
    }
}

fn check_recording(rec: &Recording, map: &ColumnMap) -> Result<(), TestCaseError> {
    prop_assert!(rec.channels_consistent());
    prop_assert_eq!(rec.n_joints(), map.joints());
    prop_assert!(rec.len() > COMMAND_LINE);
    prop_assert_eq!(rec.source.as_path(), Path::new(FILE));
    prop_assert!(rec.t.windows(2).all(|w| w[0] < w[1]), "time must strictly increase");
    for i in 0..rec.len() {
        let vision = [rec.base_x[i], rec.base_y[i], rec.theta[i]];
        let nans = vision.iter().filter(|v| v.is_nan()).count();
        prop_assert!(nans == 0 || nans == 3, "partial dropout at {}", i);
        prop_assert!(vision.iter().all(|v| v.is_nan() || v.is_finite()));
        let others = [
            rec.t[i],
            rec.gyro_rate[i],
            rec.accel_x[i],
            rec.accel_y[i],
            rec.thrust[i],
        ];
        prop_assert!(others.iter().all(|v| v.is_finite()));
        for j in 0..rec.n_joints() {
            prop_assert!(
                rec.q[j][i].is_finite() && rec.q_rate_reported[j][i].is_finite() && rec.current[j][i].is_finite()
            );
        }
    }
    // Realignment is defined.
    prop_assert_eq!(rec.realigned_time()[COMMAND_LINE], 0.0);
    Ok(())
}

fn check_error(e: &RecordingError) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(msg.contains(FILE), "message does not name the file: {}", msg);
    prop_assert_eq!(e.path(), Path::new(FILE));
    if let Some(line) = e.line() {
        prop_assert!(line >= 1, "line numbers are 1-based: {}", msg);
        prop_assert!(msg.contains(&format!("line {line}")), "{}", msg);
    }
    prop_assert!(msg.len() < 400, "message too long: {}", msg);
    Ok(())
}

/// One edit of a valid file.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(usize),
    Flip(usize, u8),
    Insert(usize, &'static [u8]),
    Delete(usize, usize),
    DuplicateLine(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let inserts: &'static [&'static [u8]] = &[
        b"\t", b"NaN", b"\r", b"\n", b"\r\n", b" ", b",", b"-", b"e", b"inf", b"NA", b"\xff", b"\0", b"1e999", b"\t\t",
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), proptest::sample::select(inserts)).prop_map(|(i, s)| Mutation::Insert(i, s)),
        (any::<usize>(), 0usize..40).prop_map(|(i, n)| Mutation::Delete(i, n)),
        any::<usize>().prop_map(Mutation::DuplicateLine),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len().max(1);
    match *m {
        Mutation::Truncate(i) => bytes.truncate(i % len),
        Mutation::Flip(i, b) => {
            if !bytes.is_empty() {
                let k = i % bytes.len();
                bytes[k] = b;
            }
        }
        Mutation::Insert(i, s) => {
            let k = i % (bytes.len() + 1);
            bytes.splice(k..k, s.iter().copied());
        }
        Mutation::Delete(i, n) => {
            let k = i % (bytes.len() + 1);
            let end = (k + n).min(bytes.len());
            if k < end {
                bytes.drain(k..end);
            }
        }
        Mutation::DuplicateLine(i) => {
            let starts: Vec<usize> = std::iter::once(0)
                .chain(
                    bytes
                        .iter()
                        .enumerate()
                        .filter(|(_, b)| **b == b'\n')
                        .map(|(k, _)| k + 1),
                )
                .filter(|&k| k < bytes.len())
                .collect();
            if let Some(&s) = starts.get(i % starts.len().max(1)) {
                let e = bytes[s..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(bytes.len(), |p| s + p + 1);
                let line = bytes[s..e].to_vec();
                bytes.splice(e..e, line);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..3000)) {
        check(&bytes, &ColumnMap::data_txt())?;
        check(&bytes, &csv_map())?;
    }

    #[test]
    fn arbitrary_text_lines_never_panic(
        lines in proptest::collection::vec("[0-9eE.+\\-\tNaInf \r,]{0,80}", 0..130)
    ) {
        let text = lines.join("\n");
        check(text.as_bytes(), &ColumnMap::data_txt())?;
        check(text.as_bytes(), &csv_map())?;
        check(text.as_bytes(), &semicolon_map())?;
        check(text.as_bytes(), &whitespace_map())?;
    }

    #[test]
    fn mutated_data_txt_never_panics(muts in proptest::collection::vec(mutation(), 1..6)) {
        let mut bytes = valid_data_txt().into_bytes();
        for m in &muts {
            apply(&mut bytes, m);
        }
        check(&bytes, &ColumnMap::data_txt())?;
        check(&bytes, &whitespace_map())?;
        let semi: Vec<u8> = bytes.iter().map(|&b| if b == b'\t' { b';' } else { b }).collect();
        check(&[b"h1\nh2\nh3\n".as_slice(), &semi].concat(), &semicolon_map())?;
    }

    #[test]
    fn mutated_csv_never_panics(muts in proptest::collection::vec(mutation(), 1..6)) {
        let map = csv_map();
        let mut bytes = valid_csv().into_bytes();
        for m in &muts {
            apply(&mut bytes, m);
        }
        check(&bytes, &map)?;
    }
}

#[test]
fn the_unmutated_fixtures_are_valid() {
    // Otherwise the mutation tests would only ever see errors.
    let rec = parse_run(valid_data_txt().as_bytes(), Path::new(FILE), &ColumnMap::data_txt()).unwrap();
    assert_eq!(rec.len(), 110);
    assert_eq!(rec.vision_dropouts(), 1);
    let rec = parse_run(valid_csv().as_bytes(), Path::new(FILE), &csv_map()).unwrap();
    assert_eq!(rec.len(), 110);
    assert_eq!(rec.n_joints(), 3);
    let semi = format!("a\nb\nc\n{}", valid_data_txt().replace('\t', ";").replace("NaN", ""));
    let rec = parse_run(semi.as_bytes(), Path::new(FILE), &semicolon_map()).unwrap();
    assert_eq!(rec.vision_dropouts(), 1);
    let spaced = valid_data_txt().replace('\t', " \t  ");
    assert_eq!(
        parse_run(spaced.as_bytes(), Path::new(FILE), &whitespace_map())
            .unwrap()
            .len(),
        110
    );
}
