//! Parameter files: the nominal vehicle loads as conventions.md fixes it,
//! and every kind of bad file gets an error naming the file and the key.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::params::{Params, ParamsError};
use std::path::Path;
use support::{abv, repo};

fn nominal_text() -> String {
    std::fs::read_to_string(repo("params/abv.toml")).unwrap()
}

fn load_err(text: &str) -> String {
    let e = Params::from_str(text, Path::new("bad.toml")).expect_err("the file must be refused");
    let msg = e.to_string();
    assert!(msg.starts_with("bad.toml"), "the message names the file: {msg}");
    msg
}

#[test]
fn nominal_vehicle_is_the_conventions_table() {
    let p = abv();
    let l = &p.file.links;
    assert_eq!(l.len(), 3);
    assert_eq!(
        (l[0].mass, l[0].inertia, l[0].cm, l[0].next),
        (14.39, 0.251, [0.0235, 0.0256], [0.193, 0.0])
    );
    assert_eq!(
        (l[1].mass, l[1].inertia, l[1].cm, l[1].next),
        (4.189, 0.0135, [0.128, 0.0047], [0.210, 0.0])
    );
    assert_eq!(
        (l[2].mass, l[2].inertia, l[2].cm, l[2].next),
        (3.518, 0.0055, [0.153, 0.0], [0.210, 0.0])
    );
    assert_eq!(p.file.imu.at, [-0.121, 0.0]);
    assert_eq!(p.file.pucks.len(), 5);
    assert_eq!(p.file.thrusters.len(), 8);
    let t3 = p.thruster(3).unwrap();
    assert_eq!((t3.at, t3.direction, t3.force), ([-0.156, -0.127], [1.0, 0.0], 0.383));
    for j in &p.file.joints {
        assert_eq!((j.torque_constant, j.current_limit), (6.0, 0.9));
    }
    let b = p.brace("brace").unwrap();
    assert_eq!((b.link, b.mass, b.inertia, b.cm), (1, 0.5, 0.002, [0.210, 0.0]));
}

#[test]
fn every_number_in_abv_names_its_source() {
    for (i, line) in nominal_text().lines().enumerate() {
        let code = line.split('#').next().unwrap().trim();
        let Some((key, value)) = code.split_once('=') else {
            continue;
        };
        let key = key.trim();
        let numeric = value
            .trim()
            .starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '[');
        if numeric && key != "id" && key != "link" {
            assert!(line.contains('#'), "line {}: `{line}` has no source comment", i + 1);
        }
    }
}

#[test]
fn zero_negative_or_nan_mass_is_refused() {
    for bad in ["0.0", "-4.189", "nan"] {
        let text = nominal_text().replacen("mass = 4.189", &format!("mass = {bad}"), 1);
        let msg = load_err(&text);
        assert!(msg.contains("link[1].mass"), "{msg}");
        assert!(msg.contains("positive"), "{msg}");
    }
}

#[test]
fn zero_or_nan_inertia_is_refused() {
    for bad in ["0.0", "-0.251", "nan"] {
        let text = nominal_text().replacen("inertia = 0.251", &format!("inertia = {bad}"), 1);
        let msg = load_err(&text);
        assert!(msg.contains("link[0].inertia"), "{msg}");
    }
}

#[test]
fn brace_with_bad_mass_is_refused() {
    let text = nominal_text().replacen("mass = 0.50", "mass = -0.5", 1);
    let msg = load_err(&text);
    assert!(msg.contains("brace[0].mass"), "{msg}");
}

#[test]
fn missing_field_is_refused() {
    let text = nominal_text().replacen("inertia = 0.0135          # kg m^2, thesis table 3.5 (I_1)\n", "", 1);
    let msg = load_err(&text);
    assert!(msg.contains("missing field") && msg.contains("inertia"), "{msg}");
    assert!(msg.contains("line"), "the message gives the line: {msg}");
}

#[test]
fn unknown_key_is_refused() {
    let text = nominal_text().replacen("inertia = 0.0135", "inertai = 0.0135", 1);
    let msg = load_err(&text);
    assert!(msg.contains("inertai"), "{msg}");
}

#[test]
fn a_plane_vector_has_exactly_two_numbers() {
    // A fixed-size array alone would silently drop the third number.
    let text = nominal_text().replacen("at = [-0.121, 0.0] ", "at = [-0.121, 0.0, 0.3] ", 1);
    assert_ne!(text, nominal_text());
    let msg = load_err(&text);
    assert!(msg.contains("[x, y]") && msg.contains("found 3"), "{msg}");
    assert!(msg.contains("line 56"), "the message gives the line: {msg}");
    let text = nominal_text().replacen("at = [-0.121, 0.0] ", "at = [-0.121] ", 1);
    assert!(load_err(&text).contains("found 1"));
}

#[test]
fn fewer_than_two_bodies_is_refused() {
    let text = "[[link]]\nmass = 1.0\ninertia = 0.1\ncm = [0.0, 0.0]\nnext = [0.1, 0.0]\n[imu]\nat = [0.0, 0.0]\n";
    let msg = load_err(text);
    assert!(msg.contains("at least two bodies"), "{msg}");
}

#[test]
fn joint_count_must_match_links() {
    let text = nominal_text().replacen(
        "[[joint]]\ntorque_constant = 6.0     # N m/A (conventions.md)",
        "[[junk]]\ntorque_constant = 6.0",
        1,
    );
    // Either an unknown table or a joint-count error, both naming the key.
    let msg = load_err(&text);
    assert!(msg.contains("junk") || msg.contains("joint"), "{msg}");
}

#[test]
fn bad_link_reference_is_refused() {
    let text = nominal_text().replacen("link = 2\nat = [0.210, 0.0]", "link = 5\nat = [0.210, 0.0]", 1);
    let msg = load_err(&text);
    assert!(msg.contains("puck[4].link"), "{msg}");
}

#[test]
fn zero_thruster_direction_is_refused() {
    let text = nominal_text().replacen("direction = [1.0, 0.0]    # +X0", "direction = [0.0, 0.0]    #", 1);
    let msg = load_err(&text);
    assert!(msg.contains("thruster[2].direction"), "{msg}");
}

#[test]
fn syntax_error_names_the_line() {
    let msg = load_err("[[link]\nmass = 1");
    assert!(msg.contains("line 1"), "{msg}");
}

#[test]
fn missing_file_is_an_io_error() {
    let e = Params::load(Path::new("/nonexistent/abv.toml")).unwrap_err();
    assert!(matches!(e, ParamsError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/abv.toml"));
}

#[test]
fn overridden_values_are_validated_too() {
    let e = Params::load_with_overrides(
        &repo("params/abv.toml"),
        &[("link[2].mass".into(), toml::Value::Float(-1.0))],
    )
    .unwrap_err();
    assert!(e.to_string().contains("link[2].mass"), "{e}");
    let e = Params::load_with_overrides(
        &repo("params/abv.toml"),
        &[("link[2].masss".into(), toml::Value::Float(1.0))],
    )
    .unwrap_err();
    assert!(matches!(e, ParamsError::Override { .. }), "{e}");
}
