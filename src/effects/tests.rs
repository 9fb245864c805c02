//! The effects file's reader and the vocabulary's parameters.

use super::*;

#[test]
fn parses_vocabulary_and_round_trips_json() {
    let text = r#"
[[effect]]
id = "joint_viscous"
joint = 1
b = 0.1
[[effect]]
id = "table_tilt"
gx = 0.002
gy = -0.001
[[effect]]
id = "encoder_delay"
samples = 2
"#;
    let e = parse(text, Path::new("e.toml"), 2).unwrap();
    assert_eq!(e.len(), 3);
    let j = serde_json::to_string(&e[0]).unwrap();
    assert_eq!(j, r#"{"id":"joint_viscous","joint":1,"b":0.1}"#);
    let back: Effect = serde_json::from_str(&j).unwrap();
    assert_eq!(back, e[0]);
}

#[test]
fn bad_effects_are_refused_with_key() {
    let e = parse(
        "[[effect]]\nid = \"joint_viscous\"\njoint = 3\nb = 0.1\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("joint"), "{e}");
    let e = parse("[[effect]]\nid = \"slosh\"\n", Path::new("e.toml"), 2).unwrap_err();
    assert!(e.to_string().contains("slosh"), "{e}");
    let e = parse("[[effect]]\nid = \"puck_drag\"\nc = -1\n", Path::new("e.toml"), 2).unwrap_err();
    assert!(e.to_string().contains("`c`"), "{e}");
    let e = parse(
        "[[effect]]\nid = \"mass_error\"\nlink = 3\nmass = 1.0\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`link` = 3"), "{e}");
    let e = parse(
        "[[effect]]\nid = \"joint_offset\"\njoint = 1\nangle = 4.0\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`angle` = 4"), "{e}");
    let e = parse("[[effect]]\nid = \"thrust_scale\"\nk = 0\n", Path::new("e.toml"), 2).unwrap_err();
    assert!(e.to_string().contains("`k` = 0"), "{e}");
    let e = parse(
        "[[effect]]\nid = \"thrust_scale\"\nscale = 0.9\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("scale"), "{e}");
}

#[test]
fn new_vocabulary_entries_parse() {
    let e = parse(
        "[[effect]]\nid = \"mass_error\"\nlink = 0\nmass = 15.11\n[[effect]]\nid = \"joint_offset\"\njoint = 1\nangle = 0.02\n[[effect]]\nid = \"thrust_scale\"\nk = 0.85\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap();
    assert_eq!(e[0], Effect::MassError { link: 0, mass: 15.11 });
    assert_eq!(e[1], Effect::JointOffset { joint: 1, angle: 0.02 });
    assert_eq!(
        serde_json::to_string(&e[2]).unwrap(),
        r#"{"id":"thrust_scale","k":0.85}"#
    );
}

#[test]
fn extras_are_read_apart_from_effects() {
    let text = "[[effect]]\nid = \"puck_drag\"\nc = 0.3\n[[extra]]\nid = \"tether\"\nanchor = [0.0, 0.0]\nat = [-0.121, 0.0]\nk = 0.5\n";
    let s = parse_with_extras(text, Path::new("e.toml"), 2).unwrap();
    assert_eq!(s.effects, vec![Effect::PuckDrag { c: 0.3 }]);
    assert_eq!(s.extras.len(), 1);
    assert_eq!(s.extras[0].id(), "tether");
    let e = parse(text, Path::new("e.toml"), 2).unwrap_err();
    assert!(e.to_string().contains("extra[0] (tether)"), "{e}");
    let e = parse_with_extras(
        "[[extra]]\nid = \"joint_spring\"\njoint = 3\nk = 0.1\nq0 = 0.0\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("extra[0] (joint_spring): `joint` = 3"), "{e}");
    let e = parse_with_extras("[[extra]]\nid = \"slosh\"\n", Path::new("e.toml"), 2).unwrap_err();
    assert!(e.to_string().contains("slosh"), "{e}");
    let e = parse_with_extras("[[effect]]\nid = \"tether\"\nk = 1.0\n", Path::new("e.toml"), 2).unwrap_err();
    assert!(e.to_string().contains("tether"), "an extra is not an effect: {e}");
}

#[test]
fn a_wrong_type_is_named_with_its_line_and_value() {
    let text = "# c\n\n[[effect]]\nid = \"puck_drag\"\nc = 0.1\n\n[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = \"lots\"\n";
    let e = parse(text, Path::new("e.toml"), 2).unwrap_err().to_string();
    assert!(
        e.starts_with("e.toml, line 10: effect[1] (joint_viscous): `b` = \"lots\": expected a number"),
        "{e}"
    );
    let e = parse(
        "[[effect]]\nid = \"joint_viscous\"\njoint = 1.5\nb = 0.1\n",
        Path::new("e.toml"),
        2,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("line 3") && e.contains("`joint` = 1.5") && e.contains("whole number"),
        "{e}"
    );
}

#[test]
fn the_thruster_slope_and_tracked_point_entries_parse_and_round_trip() {
    let text = r#"
[[effect]]
id = "thruster_scale"
thruster = 3
k = 0.8
[[effect]]
id = "thrust_axis_scale"
axis = "y"
k = 0.9
[[effect]]
id = "thrust_valve_decay"
m = 0.1
n0 = 2
[[effect]]
id = "table_slope"
gx = 0.001
gy = -0.002
gxy = 0.0005
[[effect]]
id = "tracked_point"
x = 0.02
y = -0.01
"#;
    let e = parse(text, Path::new("e.toml"), 3).unwrap();
    assert_eq!(e[0], Effect::ThrusterScale { thruster: 3, k: 0.8 });
    assert_eq!(
        e[1],
        Effect::ThrustAxisScale {
            axis: ThrustAxis::Y,
            k: 0.9
        }
    );
    assert_eq!(e[2], Effect::ThrustValveDecay { m: 0.1, n0: 2.0 });
    assert_eq!(
        e[3],
        Effect::TableSlope {
            gx: 0.001,
            gy: -0.002,
            gxx: 0.0,
            gxy: 0.0005,
            gyx: 0.0,
            gyy: 0.0
        }
    );
    assert_eq!(e[4], Effect::TrackedPoint { x: 0.02, y: -0.01 });
    let json: Vec<String> = e.iter().map(|x| serde_json::to_string(x).unwrap()).collect();
    assert_eq!(json[0], r#"{"id":"thruster_scale","thruster":3,"k":0.8}"#);
    assert_eq!(json[1], r#"{"id":"thrust_axis_scale","axis":"y","k":0.9}"#);
    assert_eq!(json[2], r#"{"id":"thrust_valve_decay","m":0.1,"n0":2.0}"#);
    assert_eq!(
        json[3],
        r#"{"id":"table_slope","gx":0.001,"gy":-0.002,"gxx":0.0,"gxy":0.0005,"gyx":0.0,"gyy":0.0}"#
    );
    assert_eq!(json[4], r#"{"id":"tracked_point","x":0.02,"y":-0.01}"#);
    for (j, x) in json.iter().zip(&e) {
        assert_eq!(serde_json::from_str::<Effect>(j).unwrap(), *x);
    }
    // The same thruster twice is a duplicate; two thrusters are two effects.
    let two = "[[effect]]\nid = \"thruster_scale\"\nthruster = 1\nk = 0.9\n[[effect]]\nid = \"thruster_scale\"\nthruster = 2\nk = 0.9\n";
    assert_eq!(parse(two, Path::new("e.toml"), 3).unwrap().len(), 2);
    let dup = two.replace("thruster = 2", "thruster = 1");
    let err = parse(&dup, Path::new("e.toml"), 3).unwrap_err().to_string();
    assert!(err.contains("thruster_scale of thruster 1"), "{err}");
}

#[test]
fn bad_thruster_slope_and_tracked_point_values_are_refused() {
    let p = Path::new("e.toml");
    let cases = [
        (
            "[[effect]]\nid = \"thruster_scale\"\nthruster = 0\nk = 0.8\n",
            "`thruster` = 0",
        ),
        (
            "[[effect]]\nid = \"thruster_scale\"\nthruster = 2\nk = -1\n",
            "`k` = -1",
        ),
        (
            "[[effect]]\nid = \"thrust_axis_scale\"\naxis = \"z\"\nk = 0.8\n",
            "\"x\" or \"y\"",
        ),
        (
            "[[effect]]\nid = \"thrust_valve_decay\"\nm = 1.5\nn0 = 2\n",
            "`m` = 1.5",
        ),
        (
            "[[effect]]\nid = \"thrust_valve_decay\"\nm = 0.1\nn0 = -1\n",
            "`n0` = -1",
        ),
        (
            "[[effect]]\nid = \"table_slope\"\ngx = 0.0\ngy = 0.0\ngyy = 3.0\n",
            "`gyy` = 3",
        ),
        ("[[effect]]\nid = \"tracked_point\"\nx = 2.0\ny = 0.0\n", "within 1 m"),
    ];
    for (text, want) in cases {
        let e = parse(text, p, 3).unwrap_err().to_string();
        assert!(e.contains(want), "{text}: {e}");
    }
}

#[test]
fn a_spread_is_read_per_parameter_or_as_one_number() {
    let p = Path::new("e.toml");
    let text = "[[effect]]\nid = \"puck_drag\"\nc = 0.3\nspread = 0.06\n[[effect]]\nid = \"table_tilt\"\ngx = 0.01\ngy = 0.0\nspread = { gx = 0.002 }\n[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\n";
    let s = parse_with_extras(text, p, 2).unwrap();
    assert_eq!(s.effects.len(), 3);
    assert_eq!(s.spread[0], [("c".to_string(), 0.06)].into_iter().collect::<Spread>());
    assert_eq!(s.spread[1], [("gx".to_string(), 0.002)].into_iter().collect::<Spread>());
    assert!(s.spread[2].is_empty());
    // The vocabulary-only reader takes one value per parameter.
    let e = parse(text, p, 2).unwrap_err().to_string();
    assert!(e.contains("line 1") && e.contains("spacearm simulate"), "{e}");
    let bad = [
        (
            "[[effect]]\nid = \"table_tilt\"\ngx = 0.01\ngy = 0.0\nspread = 0.1\n",
            "has 2 parameters (gx, gy)",
        ),
        (
            "[[effect]]\nid = \"puck_drag\"\nc = 0.3\nspread = { b = 0.1 }\n",
            "`spread` names `b`",
        ),
        (
            "[[effect]]\nid = \"puck_drag\"\nc = 0.3\nspread = -0.1\n",
            "`spread.c` = -0.1",
        ),
        (
            "[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\nspread = { joint = 1 }\n",
            "`spread` names `joint`",
        ),
        (
            "[[effect]]\nid = \"encoder_delay\"\nsamples = 2\nspread = 1\n",
            "no real-valued parameter",
        ),
    ];
    for (t, want) in bad {
        let e = parse_with_extras(t, p, 2).unwrap_err().to_string();
        assert!(e.contains(want), "{t}: {e}");
    }
}

#[test]
fn runs_draw_their_own_values_from_their_seed_and_nothing_else_moves() {
    let effects = vec![
        Effect::PuckDrag { c: 0.3 },
        Effect::JointViscous { joint: 1, b: 0.1 },
        Effect::MassError { link: 2, mass: 0.1 },
    ];
    let spread: Vec<Spread> = vec![
        [("c".to_string(), 0.06)].into_iter().collect(),
        Spread::new(),
        [("mass".to_string(), 0.2)].into_iter().collect(),
    ];
    let n = 4000;
    let runs: Vec<Vec<Effect>> = (0..n)
        .map(|i| resolve_for_run(&effects, &spread, i, 9).unwrap())
        .collect();
    // Deterministic, and the effect without a spread is untouched.
    assert_eq!(runs[7], resolve_for_run(&effects, &spread, 7, 9).unwrap());
    assert_ne!(runs[7], resolve_for_run(&effects, &spread, 7, 10).unwrap());
    assert!(runs.iter().all(|r| r[1] == effects[1]));
    // The drag's values: mean 0.3 and 1σ 0.06 (a normal barely touched
    // by its truncation at 0, 5σ away).
    let c: Vec<f64> = runs.iter().map(|r| r[0].real_parameters()[0].1).collect();
    let mean = c.iter().sum::<f64>() / n as f64;
    let sd = (c.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    assert!((mean - 0.3).abs() < 4.0 * 0.06 / (n as f64).sqrt(), "{mean}");
    assert!((sd - 0.06).abs() < 0.004, "{sd}");
    // The mass is drawn again below zero: every value is physical.
    assert!(runs.iter().all(|r| r[2].check(2).is_ok()));
    // No spread: the effects as given.
    assert_eq!(resolve_for_run(&effects, &[], 3, 1).unwrap(), effects);
}

#[test]
fn a_truth_without_spread_is_the_effect_alone_and_with_one_carries_its_runs() {
    let e = Effect::TableTilt { gx: 0.01, gy: 0.0 };
    let plain = EffectTruth::list(&[e], &[], &["run01.txt".into()], &[vec![e]]);
    assert_eq!(
        serde_json::to_string(&plain[0]).unwrap(),
        serde_json::to_string(&e).unwrap()
    );
    let sp: Vec<Spread> = vec![[("gx".to_string(), 0.002)].into_iter().collect()];
    let names = vec!["run01.txt".to_string(), "run02.txt".to_string()];
    let per_run = vec![
        vec![Effect::TableTilt { gx: 0.011, gy: 0.0 }],
        vec![Effect::TableTilt { gx: 0.009, gy: 0.0 }],
    ];
    let t = EffectTruth::list(&[e], &sp, &names, &per_run);
    let j = serde_json::to_string(&t[0]).unwrap();
    assert_eq!(
        j,
        r#"{"id":"table_tilt","gx":0.01,"gy":0.0,"spread":{"gx":0.002},"per_run":{"run01.txt":{"gx":0.011},"run02.txt":{"gx":0.009}}}"#
    );
    let back: EffectTruth = serde_json::from_str(&j).unwrap();
    assert_eq!(back, t[0]);
}

#[test]
fn duplicates_and_delays_longer_than_the_run_are_refused() {
    let text = "[[effect]]\nid = \"puck_drag\"\nc = 0.1\n\n[[effect]]\nid = \"puck_drag\"\nc = 0.2\n";
    let e = parse(text, Path::new("e.toml"), 2).unwrap_err().to_string();
    assert!(e.contains("line 5") && e.contains("repeats effect[0] on line 1"), "{e}");
    // The same effect on two joints is two effects.
    let two = "[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\n[[effect]]\nid = \"joint_viscous\"\njoint = 2\nb = 0.1\n";
    assert_eq!(parse(two, Path::new("e.toml"), 2).unwrap().len(), 2);
    let delay = "[[effect]]\nid = \"encoder_delay\"\nsamples = 100000\n";
    assert!(parse(delay, Path::new("e.toml"), 2).is_ok());
    let e = parse_for_run(delay, Path::new("e.toml"), 2, Some(433))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`samples` = 100000") && e.contains("433 lines"), "{e}");
    assert!(parse_for_run(&delay.replace("100000", "3"), Path::new("e.toml"), 2, Some(433)).is_ok());
}
