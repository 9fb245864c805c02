//! `spacearm params` end to end.

use assert_cmd::Command;

fn spacearm() -> Command {
    Command::cargo_bin("spacearm").unwrap()
}

#[test]
fn prints_tables_and_audit() {
    let out = spacearm()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("params")
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    for needle in [
        "Table 3.3",
        "Table 3.4",
        "Table 3.5",
        "H⁺",
        "Audit of the published tables",
        "INCONSISTENT",
    ] {
        assert!(text.contains(needle), "missing {needle}");
    }
}

#[test]
fn json_has_the_documented_content() {
    let out = spacearm()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["params", "--json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(v["mu"].as_array().unwrap().len(), 4);
    assert!(
        v["barycentric"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["vector"] == "r*" && r["link"] == 1)
    );
    assert_eq!(v["home"]["h_plus"].as_array().unwrap().len(), 5);
    assert!(
        v["findings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["id"] == "mu-vs-masses" && f["consistent"] == false)
    );
}

#[test]
fn bad_params_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[link]]\nmass = -1\ninertia = 1\ncm=[0,0]\nnext=[1,0]\n[[link]]\nmass = 1\ninertia = 1\ncm=[0,0]\nnext=[1,0]\n[[joint]]\ntorque_constant=1\ncurrent_limit=1\n[imu]\nat=[0,0]\n").unwrap();
    let out = spacearm().args(["params", "--params"]).arg(&bad).assert().failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("bad.toml") && err.contains("link[0].mass"), "{err}");
}

#[test]
fn help_teaches_with_examples() {
    let out = spacearm().args(["params", "--help"]).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("Examples"));
}
