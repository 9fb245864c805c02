//! Unit tests of the column map (the file-level ones are in tests/recording_*.rs).

use std::path::Path;

use super::*;

fn load(text: &str) -> Result<ColumnMap, ColumnMapError> {
    ColumnMap::from_toml_str(text, Path::new("map.toml"))
}

/// A minimal valid map with one joint; `extra` is appended.
fn minimal(extra: &str) -> String {
    let mut s = String::from("joints = 1\n");
    s.push_str(extra);
    for (i, (q, u, j)) in [
        ("time", "s", None),
        ("base_x", "m", None),
        ("base_y", "m", None),
        ("theta", "rad", None),
        ("gyro_rate", "rad/s", None),
        ("accel_x", "m/s^2", None),
        ("accel_y", "m/s^2", None),
        ("joint_angle", "rad", Some(1)),
        ("current", "A", Some(1)),
    ]
    .into_iter()
    .enumerate()
    {
        s.push_str(&format!(
            "[[column]]\nindex = {}\nquantity = \"{q}\"\nunit = \"{u}\"\n",
            i + 1
        ));
        if let Some(j) = j {
            s.push_str(&format!("joint = {j}\n"));
        }
    }
    s
}

#[test]
fn minimal_map_loads_with_defaults() {
    let m = load(&minimal("")).unwrap();
    assert_eq!(m.delimiter(), Delimiter::Tab);
    assert_eq!(m.header_lines(), 0);
    assert_eq!(m.missing(), "NaN");
    assert_eq!(m.field_count(), 9);
    assert!(m.column(Quantity::Thrust, None).is_none());
}

#[test]
fn bad_unit_names_the_key_and_the_allowed_units() {
    let text = minimal("").replace("unit = \"rad\"\n", "unit = \"furlong\"\n");
    let e = load(&text).unwrap_err().to_string();
    assert!(e.contains("map.toml"), "{e}");
    assert!(e.contains("column[3].unit"), "{e}");
    assert!(e.contains("\"furlong\""), "{e}");
    assert!(e.contains("expected one of rad, deg"), "{e}");
}

#[test]
fn unit_of_the_wrong_dimension_is_rejected() {
    let text = minimal("").replace(
        "quantity = \"base_x\"\nunit = \"m\"",
        "quantity = \"base_x\"\nunit = \"deg\"",
    );
    let e = load(&text).unwrap_err().to_string();
    assert!(e.contains("column[1].unit") && e.contains("m, mm, cm, in"), "{e}");
}

#[test]
fn unknown_key_is_a_syntax_error_naming_the_key() {
    let e = load(&minimal("delimeter = \"tab\"\n")).unwrap_err();
    assert!(matches!(e, ColumnMapError::Syntax { .. }), "{e:?}");
    assert!(e.to_string().contains("delimeter"), "{e}");
}

#[test]
fn missing_quantity_is_named() {
    let text = minimal("")
        .replace("quantity = \"accel_y\"", "quantity = \"thrust\"")
        .replace(
            "quantity = \"thrust\"\nunit = \"m/s^2\"",
            "quantity = \"thrust\"\nunit = \"N\"",
        );
    let e = load(&text).unwrap_err().to_string();
    assert!(e.contains("accel_y"), "{e}");
}

#[test]
fn duplicate_quantity_and_duplicate_index_are_rejected() {
    let dup_q = minimal("").replace("quantity = \"base_y\"", "quantity = \"base_x\"");
    let e = load(&dup_q).unwrap_err().to_string();
    assert!(e.contains("column[2].quantity") && e.contains("already mapped"), "{e}");
    let dup_i = minimal("ignore = [3]\n");
    let e = load(&dup_i).unwrap_err().to_string();
    assert!(e.contains("column[2].index"), "{e}");
}

#[test]
fn gap_in_fields_is_rejected_and_ignore_fills_it() {
    let gap = minimal("").replace("index = 9\n", "index = 11\n");
    let e = load(&gap).unwrap_err().to_string();
    assert!(e.contains("field 9 is neither"), "{e}");
    let filled = minimal("ignore = [10, 9]\n").replace("index = 9\n", "index = 11\n");
    let m = load(&filled).unwrap();
    assert_eq!(m.field_count(), 11);
    assert_eq!(m.ignored(), &[9, 10]);
}

#[test]
fn joint_keys_are_checked() {
    let e = load(&minimal("").replace("joint = 1\n", "joint = 2\n"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("column[7].joint") && e.contains("from 1 to joints = 1"),
        "{e}"
    );
    let e = load(&minimal("").replace("unit = \"s\"\n", "unit = \"s\"\njoint = 1\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("column[0].joint"), "{e}");
}

#[test]
fn frame_and_sign_are_checked_and_applied() {
    let e = load(&minimal("").replace("unit = \"s\"\n", "unit = \"s\"\nframe = \"imu\"\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("column[0].frame"), "{e}");
    let e = load(&minimal("").replace("unit = \"m\"\n", "unit = \"m\"\nsign = 2\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("column[1].sign") && e.contains("1 or -1"), "{e}");
    let m = load(
        &minimal("")
            .replace("unit = \"rad/s\"\n", "unit = \"rad/s\"\nframe = \"imu\"\nsign = -1\n")
            .replace(
                "quantity = \"accel_y\"\nunit = \"m/s^2\"\n",
                "quantity = \"accel_y\"\nunit = \"m/s^2\"\nframe = \"imu\"\n",
            ),
    )
    .unwrap();
    assert_eq!(m.column(Quantity::GyroRate, None).unwrap().scale().to_si(2.0), 2.0);
    assert_eq!(m.column(Quantity::AccelY, None).unwrap().scale().to_si(2.0), -2.0);
}

#[test]
fn data_txt_scales_follow_the_conventions_table() {
    let m = ColumnMap::data_txt();
    assert_eq!(m.field_count(), 14);
    let s = |q, j| m.column(q, j).unwrap().scale();
    assert_eq!(s(Quantity::BaseX, None).to_si(1000.0), 1.0);
    assert_eq!(s(Quantity::GyroRate, None).to_si(180.0), -std::f64::consts::PI);
    assert_eq!(s(Quantity::AccelX, None).to_si(1.0), 9.80665);
    assert_eq!(s(Quantity::AccelY, None).to_si(1.0), -9.80665);
    assert_eq!(s(Quantity::Thrust, None).to_si(1.0), 4.4482216);
    assert_eq!(m.column(Quantity::Current, Some(2)).unwrap().index, 14);
}
