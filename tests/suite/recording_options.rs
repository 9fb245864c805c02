//! Every reading option of a column map on small synthetic logs: offset,
//! scale and sign per channel, optional channels, layouts by field count,
//! the time base, the alignment rules, the joint commands and their modes,
//! the base wrench's frames; and the map errors that name key and value.

use std::f64::consts::PI;
use std::path::Path;

use spacearm::recording::{ColumnMap, ColumnMapError, CommandKind, Recording, RecordingError, parse_run};

/// A one-joint CSV map: time, x, y, θ, gyro, a_x, a_y, q1, then what
/// `extra_columns` adds; `tables` is appended at the top level.
fn map_text(top: &str, extra_columns: &str, tables: &str) -> String {
    let mut s = format!("delimiter = \"comma\"\njoints = 1\n{top}\n");
    for (i, (q, u)) in [
        ("time", "s"),
        ("base_x", "m"),
        ("base_y", "m"),
        ("theta", "rad"),
        ("gyro_rate", "rad/s"),
        ("accel_x", "m/s^2"),
        ("accel_y", "m/s^2"),
    ]
    .into_iter()
    .enumerate()
    {
        s += &format!("[[column]]\nindex = {}\nquantity = \"{q}\"\nunit = \"{u}\"\n", i + 1);
    }
    s += "[[column]]\nindex = 8\nquantity = \"joint_angle\"\njoint = 1\nunit = \"rad\"\n";
    s += extra_columns;
    s += tables;
    s
}

fn map(top: &str, extra: &str, tables: &str) -> ColumnMap {
    ColumnMap::from_toml_str(&map_text(top, extra, tables), Path::new("map.toml")).unwrap()
}

fn map_err(top: &str, extra: &str, tables: &str) -> String {
    let e = ColumnMap::from_toml_str(&map_text(top, extra, tables), Path::new("map.toml")).unwrap_err();
    assert!(
        matches!(e, ColumnMapError::Invalid { .. } | ColumnMapError::Syntax { .. }),
        "{e:?}"
    );
    let s = e.to_string();
    assert!(s.contains("map.toml"), "{s}");
    s
}

/// `n` lines of 8 fields at 10 Hz with joint 1 at `q(i)`, then `extra(i)`
/// appended to each line.
fn log(n: usize, q: impl Fn(usize) -> f64, extra: impl Fn(usize) -> String) -> String {
    (0..n)
        .map(|i| {
            format!(
                "{},1.0,2.0,{},0.5,0.1,0.2,{}{}\n",
                1.0 + 0.1 * i as f64,
                0.01 * i as f64,
                q(i),
                extra(i)
            )
        })
        .collect()
}

fn parse(text: &str, m: &ColumnMap) -> Result<Recording, RecordingError> {
    parse_run(text.as_bytes(), Path::new("run.csv"), m)
}

const ALIGN_1: &str = "[align]\nline = 1\n";

#[test]
fn offset_scale_and_sign_apply_per_channel_in_the_columns_unit() {
    let extra =
        "[[column]]\nindex = 9\nquantity = \"current\"\njoint = 1\nunit = \"mA\"\nscale = 2\noffset = -10\nsign = -1\n";
    let text = map_text("", extra, ALIGN_1)
        .replace(
            "index = 8\nquantity = \"joint_angle\"\njoint = 1\nunit = \"rad\"\n",
            "index = 8\nquantity = \"joint_angle\"\njoint = 1\nunit = \"deg\"\noffset = 90\n",
        )
        .replace("unit = \"s\"\n", "unit = \"ms\"\nscale = 1000\noffset = 5000\n");
    let m = ColumnMap::from_toml_str(&text, Path::new("map.toml")).unwrap();
    let r = parse(&log(5, |_| 45.0, |i| format!(",{}", 100 + i)), &m).unwrap();
    // 45° + 90° = 135° = 3π/4.
    assert!((r.q[0][0] - 0.75 * PI).abs() < 1e-12);
    // (2 × 100 − 10) mA, negated.
    assert!((r.current[0][0] + 0.190).abs() < 1e-12 && (r.current[0][4] + 0.198).abs() < 1e-12);
    // (1000 × 1.0 + 5000) ms.
    assert!((r.t[0] - 6.0).abs() < 1e-12 && (r.t[1] - 6.1).abs() < 1e-12);
    assert!(r.current_recorded);
}

#[test]
fn a_non_finite_or_zero_offset_or_scale_is_a_map_error_naming_key_and_value() {
    let col = |k: &str| format!("[[column]]\nindex = 9\nquantity = \"joint_rate\"\njoint = 1\nunit = \"rad/s\"\n{k}\n");
    for (k, key, value) in [
        ("offset = nan", "column[8].offset", "NaN"),
        ("offset = inf", "column[8].offset", "inf"),
        ("scale = -inf", "column[8].scale", "-inf"),
        ("scale = 0", "column[8].scale", "0"),
    ] {
        let e = map_err("", &col(k), "");
        assert!(e.contains(key) && e.contains(value), "{k}: {e}");
    }
    let t = map_text("", "", "").replace("unit = \"s\"\n", "unit = \"s\"\nscale = -1\n");
    let e = ColumnMap::from_toml_str(&t, Path::new("map.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("column[0].scale") && e.contains("positive"), "{e}");
    let cols = "[[column]]\nindex = 9\nquantity = \"joint_command\"\njoint = 1\n[[column]]\nindex = 10\nquantity = \"command_mode\"\n";
    let e = map_err(
        "",
        cols,
        "[command]\n[[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"rad\"\nscale = nan\n",
    );
    assert!(e.contains("command.mode[0].scale") && e.contains("NaN"), "{e}");
    let e = map_err(
        "",
        cols,
        "[command]\n[[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"rad\"\noffset = inf\n",
    );
    assert!(e.contains("command.mode[0].offset") && e.contains("inf"), "{e}");
}

#[test]
fn current_is_optional_for_every_joint_or_none() {
    let m = map("", "", ALIGN_1);
    let r = parse(&log(5, |_| 0.1, |_| String::new()), &m).unwrap();
    assert!(!r.current_recorded);
    assert!(r.current[0].iter().all(|c| c.is_nan()));
    // With two joints, a current for only one of them is an error.
    let text = map_text("", "[[column]]\nindex = 9\nquantity = \"joint_angle\"\njoint = 2\nunit = \"rad\"\n[[column]]\nindex = 10\nquantity = \"current\"\njoint = 1\nunit = \"A\"\n", "")
        .replace("joints = 1", "joints = 2");
    let e = ColumnMap::from_toml_str(&text, Path::new("map.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint = 2") && e.contains("current is mapped for some joints"),
        "{e}"
    );
}

#[test]
fn layouts_are_selected_by_the_field_count_and_optional_columns_may_be_absent() {
    let extra = "[[column]]\nindex = 9\nquantity = \"joint_command\"\njoint = 1\n[[column]]\nindex = 10\nquantity = \"command_mode\"\n";
    let cmd = "[command]\nmeaning = \"unknown\"\n[[command.mode]]\nvalue = 0\nmeaning = \"none\"\n[[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"deg\"\n";
    let m = map("field_counts = [9, 10]", extra, &format!("{ALIGN_1}{cmd}"));
    assert_eq!(m.field_counts(), &[9, 10]);
    let with_mode = parse(&log(4, |_| 0.1, |i| format!(",90,{}", i % 2)), &m).unwrap();
    let c = with_mode.command.as_ref().unwrap();
    assert_eq!(
        c.kind,
        [
            CommandKind::None,
            CommandKind::Angle,
            CommandKind::None,
            CommandKind::Angle
        ]
    );
    assert!(c.value[0][0].is_nan() && (c.value[0][1] - PI / 2.0).abs() < 1e-12);
    let without = parse(&log(4, |_| 0.1, |_| ",90".into()), &m).unwrap();
    let c = without.command.as_ref().unwrap();
    assert!(c.kind.iter().all(|k| *k == CommandKind::Unknown) && c.value[0][0] == 90.0);
    // A required column past the smallest layout is an error.
    let e = map_err("field_counts = [7, 10]", extra, cmd);
    assert!(e.contains("joint_angle") && e.contains("7-field layout"), "{e}");
    // A file whose lines change layout names the line and the count.
    let mut text = log(4, |_| 0.1, |_| ",90,1".into());
    text.push_str("1.9,1,2,0,0,0,0,0.1,90\n");
    let e = parse(&text, &m).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::FieldCount {
                line: 5,
                expected: 10,
                found: 9,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn leading_lines_without_a_stamp_are_dropped_and_a_run_of_them_cannot_be_used() {
    let m = map("", "", &format!("{ALIGN_1}[time]\nno_stamp = 0\n"));
    let text = log(6, |_| 0.1, |_| String::new());
    let zeroed: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i < 2 {
                format!("0,{}\n", l.split_once(',').unwrap().1)
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let r = parse(&zeroed, &m).unwrap();
    assert_eq!(r.len(), 4);
    assert!((r.t[0] - 1.2).abs() < 1e-12);
    assert!(r.notes[0].contains("lines 1–2 carry no time stamp"), "{:?}", r.notes);
    let all: String = text
        .lines()
        .map(|l| format!("0,{}\n", l.split_once(',').unwrap().1))
        .collect();
    let e = parse(&all, &m).unwrap_err();
    assert!(matches!(e, RecordingError::NoStamps { lines: 6, .. }), "{e}");
    // Without no_stamp, a zero stamp is a time like any other.
    let plain = map("", "", ALIGN_1);
    assert!(matches!(
        parse(&zeroed, &plain),
        Err(RecordingError::DuplicateTime { line: 2, .. })
    ));
}

#[test]
fn repeated_stamps_are_an_error_by_default_and_held_poses_when_asked() {
    // Stamps 1.0, 1.0, 1.1, 1.2, 1.2, 1.2, 1.3, 1.4.
    let stamps = [1.0, 1.0, 1.1, 1.2, 1.2, 1.2, 1.3, 1.4];
    let text: String = stamps
        .iter()
        .enumerate()
        .map(|(i, t)| format!("{t},1,2,0.1,0.5,0,0,{}\n", 0.01 * i as f64))
        .collect();
    let e = parse(&text, &map("", "", ALIGN_1)).unwrap_err();
    assert!(matches!(e, RecordingError::DuplicateTime { line: 2, .. }), "{e}");
    let r = parse(
        &text,
        &map("", "", &format!("{ALIGN_1}[time]\nrepeated = \"held_pose\"\n")),
    )
    .unwrap();
    let want = [1.0, 1.05, 1.1, 1.2, 1.2 + 0.1 / 3.0, 1.2 + 0.2 / 3.0, 1.3, 1.4];
    for (a, b) in r.t.iter().zip(want) {
        assert!((a - b).abs() < 1e-12, "{:?}", r.t);
    }
    let held: Vec<bool> = (0..r.len()).map(|i| !r.vision_ok(i)).collect();
    assert_eq!(held, [false, true, false, false, true, true, false, false]);
    assert!(r.q[0].iter().all(|q| q.is_finite()), "the other channels are samples");
    // A stamp going back is still an error.
    let back = text.replace("1.3,", "1.15,");
    let e = parse(
        &back,
        &map("", "", &format!("{ALIGN_1}[time]\nrepeated = \"held_pose\"\n")),
    )
    .unwrap_err();
    assert!(matches!(e, RecordingError::TimeNotIncreasing { line: 7, .. }), "{e}");
}

#[test]
fn alignment_by_line_by_time_and_by_power_on() {
    let text = log(30, |i| if i < 12 { 0.0 } else { 1.5 }, |_| String::new());
    let r = parse(&text, &map("", "", "[align]\nline = 5\n")).unwrap();
    assert_eq!(r.align, 4);
    assert_eq!(r.realigned_time()[4], 0.0);
    let r = parse(&text, &map("", "", "[align]\ntime = 2.05\n")).unwrap();
    assert_eq!(r.align, 11, "the first line at or after t = 2.05 s");
    let r = parse(&text, &map("", "", "[align]\nevent = \"power_on\"\n")).unwrap();
    assert_eq!(r.align, 12);
    assert!(r.q[0][..12].iter().all(|q| q.is_nan()) && r.q[0][12] == 1.5);
    // Not found: the reason, not a silent default.
    let e = parse(&text, &map("", "", "[align]\ntime = 9.0\n")).unwrap_err();
    assert!(
        matches!(e, RecordingError::NoAlignment { .. }) && e.to_string().contains("t = 9"),
        "{e}"
    );
    let e = parse(&text, &map("", "", "[align]\nline = 31\n")).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::TooShort {
                lines: 30,
                needed: 31,
                ..
            }
        ),
        "{e}"
    );
    let never = log(30, |_| 0.0, |_| String::new());
    let e = parse(&never, &map("", "", "[align]\nevent = \"power_on\"\n")).unwrap_err();
    assert!(e.to_string().contains("never powers on"), "{e}");
    // The default is line 101, as in Data.txt.
    let e = parse(&text, &map("", "", "")).unwrap_err();
    assert!(matches!(e, RecordingError::TooShort { needed: 101, .. }), "{e}");
    // One rule only, and a valid one.
    for (t, want) in [
        ("[align]\nline = 3\ntime = 1.0\n", "exactly one"),
        ("[align]\nline = 0\n", "1-based"),
        ("[align]\nevent = \"air_on\"\n", "power_on"),
        ("[align]\ntime = nan\n", "finite"),
    ] {
        let e = map_err("", "", t);
        assert!(e.contains("align") && e.contains(want), "{t}: {e}");
    }
}

#[test]
fn a_gap_is_an_error_by_default() {
    let mut text = log(40, |_| 0.1, |_| String::new());
    text = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i >= 25 {
                let (t, rest) = l.split_once(',').unwrap();
                format!("{},{rest}\n", t.parse::<f64>().unwrap() + 5.0)
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let e = parse(&text, &map("", "", ALIGN_1)).unwrap_err();
    assert!(matches!(e, RecordingError::TimeGap { line: 26, .. }), "{e}");
    // With truncate, the run ends before the gap (20 lines after line 1 are left).
    let r = parse(
        &text,
        &map("", "", &format!("{ALIGN_1}[time]\non_gap = \"truncate\"\n")),
    )
    .unwrap();
    assert_eq!(r.len(), 25);
}

#[test]
fn command_meanings_come_from_the_mode_and_only_a_torque_is_a_torque() {
    let extra = "[[column]]\nindex = 9\nquantity = \"joint_command\"\njoint = 1\n[[column]]\nindex = 10\nquantity = \"command_mode\"\n";
    let cmd = "[command]\n\
        [[command.mode]]\nvalue = 0\nmeaning = \"none\"\n\
        [[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"deg\"\n\
        [[command.mode]]\nvalue = 2\nmeaning = \"current\"\nunit = \"mA\"\nscale = 2.69\n\
        [[command.mode]]\nvalue = 3\nmeaning = \"rate\"\nunit = \"deg/s\"\n\
        [[command.mode]]\nvalue = 4\nmeaning = \"torque\"\nunit = \"N mm\"\n\
        [[command.mode]]\nvalue = 5\nmeaning = \"raw\"\n";
    let m = map("", extra, &format!("{ALIGN_1}{cmd}"));
    let r = parse(&log(6, |_| 0.1, |i| format!(",100,{i}")), &m).unwrap();
    let c = r.command.as_ref().unwrap();
    use CommandKind::*;
    assert_eq!(c.kind, [None, Angle, Current, Rate, Torque, Raw]);
    let v = &c.value[0];
    assert!(v[0].is_nan());
    assert!((v[1] - 100.0 * PI / 180.0).abs() < 1e-12);
    assert!((v[2] - 0.269).abs() < 1e-12, "2.69 mA per count: {}", v[2]);
    assert!((v[3] - 100.0 * PI / 180.0).abs() < 1e-12);
    assert!((v[4] - 0.1).abs() < 1e-12);
    assert_eq!(v[5], 100.0);
    let torques: Vec<Option<f64>> = (0..6).map(|i| r.commanded_torque(0, i)).collect();
    assert_eq!(torques.iter().filter(|t| t.is_some()).count(), 1);
    assert!((torques[4].unwrap() - 0.1).abs() < 1e-12);
    // A mode the map does not list names the line, the field and the value.
    let e = parse(&log(6, |_| 0.1, |i| format!(",100,{}", if i == 3 { 9 } else { 1 })), &m).unwrap_err();
    assert!(
        matches!(e, RecordingError::UnknownMode { line: 4, field: 10, .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("mode 9") && e.to_string().contains("4 (torque, N mm)"),
        "{e}"
    );
}

#[test]
fn command_tables_are_checked() {
    let cmd_col = "[[column]]\nindex = 9\nquantity = \"joint_command\"\njoint = 1\n";
    let mode_col = "[[column]]\nindex = 10\nquantity = \"command_mode\"\n";
    let both = format!("{cmd_col}{mode_col}");
    for (extra, tables, want) in [
        (cmd_col, "", "need a [command] table"),
        ("", "[command]\n", "no joint_command column"),
        (both.as_str(), "[command]\n", "needs the [[command.mode]] values"),
        (
            cmd_col,
            "[command]\n[[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"rad\"\n",
            "needs a command_mode column",
        ),
        (
            both.as_str(),
            "[command]\n[[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"rad\"\n[[command.mode]]\nvalue = 1\nmeaning = \"rate\"\nunit = \"rad/s\"\n",
            "already listed",
        ),
        (
            both.as_str(),
            "[command]\n[[command.mode]]\nvalue = 0\nmeaning = \"none\"\nunit = \"rad\"\n",
            "takes no unit",
        ),
        (
            both.as_str(),
            "[command]\n[[command.mode]]\nvalue = 1\nmeaning = \"angle\"\nunit = \"A\"\n",
            "rad, deg",
        ),
        (
            both.as_str(),
            "[command]\n[[command.mode]]\nvalue = 1\nmeaning = \"thrust\"\n",
            "none, angle, rate",
        ),
        (
            "[[column]]\nindex = 9\nquantity = \"command_mode\"\n",
            "",
            "joint_command",
        ),
        (
            "[[column]]\nindex = 9\nquantity = \"joint_command\"\njoint = 1\nunit = \"rad\"\n",
            "[command]\n",
            "takes no unit",
        ),
    ] {
        let e = map_err("", extra, tables);
        assert!(e.contains(want), "{tables}: {e}");
    }
}

#[test]
fn the_base_wrench_is_kept_in_the_table_frame() {
    let wrench = |frame: &str| {
        format!(
            "[[column]]\nindex = 9\nquantity = \"base_force_x\"\nunit = \"N\"\nframe = \"{frame}\"\n\
             [[column]]\nindex = 10\nquantity = \"base_force_y\"\nunit = \"N\"\nframe = \"{frame}\"\n\
             [[column]]\nindex = 11\nquantity = \"base_torque\"\nunit = \"N m\"\n"
        )
    };
    // θ = 0.01 i; a force of 1 N along link 0's x.
    let text = log(5, |_| 0.1, |_| ",1.0,0.0,0.25".into());
    let r = parse(&text, &map("", &wrench("table"), ALIGN_1)).unwrap();
    let w = r.wrench.as_ref().unwrap();
    assert_eq!((w.fx[3], w.fy[3], w.tz[3]), (1.0, 0.0, 0.25));
    let r = parse(&text, &map("", &wrench("link0"), ALIGN_1)).unwrap();
    let w = r.wrench.as_ref().unwrap();
    for i in 0..5 {
        let th = 0.01 * i as f64;
        assert!((w.fx[i] - th.cos()).abs() < 1e-15 && (w.fy[i] - th.sin()).abs() < 1e-15);
    }
    let r = parse(&text.replace(",1.0,0.0,0.25", ""), &map("", "", ALIGN_1)).unwrap();
    assert!(r.wrench.is_none());
    // All three or none, and one frame.
    let e = map_err(
        "",
        &wrench("table").replace(
            "index = 11\nquantity = \"base_torque\"\nunit = \"N m\"\n",
            "index = 11\nquantity = \"thrust\"\nunit = \"N\"\n",
        ),
        "",
    );
    assert!(e.contains("base_torque"), "{e}");
    let mixed = wrench("table").replacen("frame = \"table\"", "frame = \"link0\"", 1);
    let e = map_err("", &mixed, "");
    assert!(
        e.contains("column[9].frame") && e.contains("frame of base_force_x"),
        "{e}"
    );
    let e = map_err("", &wrench("imu"), "");
    assert!(e.contains("table, link0"), "{e}");
}

#[test]
fn run_patterns_and_time_options_are_checked() {
    for (t, want) in [
        ("[runs]\npattern = \"logs/ExpLog*\"\n", "without a path separator"),
        ("[runs]\npattern = \"\"\n", "file-name pattern"),
        ("[time]\nrepeated = \"hold\"\n", "error, held_pose"),
        ("[time]\non_gap = \"skip\"\n", "error, truncate"),
        ("[time]\nno_stamp = inf\n", "finite"),
    ] {
        let e = map_err("", "", t);
        assert!(e.contains(want), "{t}: {e}");
    }
}
