//! The index page of `spacearm reproduce` as a reader meets it: the
//! findings first and linked, the data said to be simulated, the diagnosed
//! parameters beside the truth, §4.6 and the diagnosis reconciled in
//! numbers the page also prints elsewhere, and a layout that fits a narrow
//! screen. Also the figures' run shades and dropout legend.

mod support;

use assert_cmd::Command;
use serde_json::Value;
use spacearm::plot::Style;
use std::sync::OnceLock;
use support::repo;

struct Out {
    _dir: tempfile::TempDir,
    root: std::path::PathBuf,
    html: String,
}

/// One `spacearm reproduce` for every test of this file.
fn out() -> &'static Out {
    static OUT: OnceLock<Out> = OnceLock::new();
    OUT.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        Command::cargo_bin("spacearm")
            .unwrap()
            .current_dir(repo("."))
            .args(["reproduce", "--quiet", "--out"])
            .arg(&root)
            .assert()
            .success();
        let html = std::fs::read_to_string(root.join("index.html")).unwrap();
        Out { _dir: dir, root, html }
    })
}

/// The HTML of the section with this id.
fn section(id: &str) -> &'static str {
    let h = &out().html;
    let start = h
        .find(&format!("<section id=\"{id}\">"))
        .unwrap_or_else(|| panic!("no section {id}"));
    let end = start + h[start..].find("</section>").unwrap();
    &h[start..end]
}

/// Text with the tags removed and the entities the page uses decoded.
fn text(html: &str) -> String {
    let mut out = String::new();
    let mut tag = false;
    for c in html.chars() {
        match c {
            '<' => tag = true,
            '>' => tag = false,
            _ if !tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&")
}

#[test]
fn findings_open_the_page_before_any_figure() {
    let h = &out().html;
    assert_eq!(h.matches("id=\"findings\"").count(), 1);
    let f = h.find("id=\"findings\"").unwrap();
    let img = h.find("<img").expect("the page has figures");
    assert!(f < img, "findings at byte {f}, first image at {img}");
    assert!(f < h.find("<nav").unwrap(), "the findings come before the contents");
    // One card per experiment, each with its five lines.
    let s = section("findings");
    assert_eq!(s.matches("<div class=\"card\">").count(), 3);
    for line in ["Explained", "Not explained", "Missing physics", "Held-out runs", "§4.6"] {
        assert_eq!(s.matches(&format!(">{line}</a>")).count(), 3, "{line}");
    }
}

#[test]
fn every_link_of_the_findings_points_to_a_section_of_the_page() {
    let s = section("findings");
    let links: Vec<&str> = s
        .split("href=\"#")
        .skip(1)
        .map(|p| &p[..p.find('"').unwrap()])
        .collect();
    assert!(links.len() >= 3 * 6, "{} links", links.len());
    for l in &links {
        assert!(
            out().html.contains(&format!("<section id=\"{l}\">")),
            "the findings link to #{l}, which is not a section"
        );
    }
    for e in ["1dof", "2dof", "thruster"] {
        for id in [e.to_string(), format!("diagnose-{e}"), format!("alternate-{e}")] {
            assert!(links.contains(&id.as_str()), "no link to #{id}");
        }
    }
}

#[test]
fn the_page_says_the_runs_are_simulated() {
    let t = text(section("findings"));
    assert!(
        t.contains("data/1dof, ") && t.contains("data/thruster are simulated"),
        "{t}"
    );
    assert!(t.contains("made by spacearm"), "the truth file's note is quoted");
}

#[test]
fn diagnosed_parameters_stand_beside_the_truth() {
    let f = section("findings");
    let t = text(f);
    assert!(f.contains("<th>truth</th>"));
    for e in ["1dof", "2dof", "thruster"] {
        let truth: Value =
            serde_json::from_str(&std::fs::read_to_string(repo(&format!("data/{e}/truth.json"))).unwrap()).unwrap();
        let diag: Value = serde_json::from_str(
            &std::fs::read_to_string(out().root.join(format!("diagnose/{e}/diagnosis.json"))).unwrap(),
        )
        .unwrap();
        let effects = diag["effects"].as_array().unwrap();
        assert!(!effects.is_empty(), "{e}: the bundled runs have effects to find");
        for d in effects {
            let id = d["id"].as_str().unwrap();
            let index = d.get("joint").or_else(|| d.get("link"));
            let same = |x: &Value| x["id"] == d["id"] && x.get("joint").or_else(|| x.get("link")) == index;
            let t_effect = truth["effects"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| same(x))
                .unwrap_or_else(|| panic!("{e}: {id} is not in the truth"));
            for (name, v) in d.as_object().unwrap() {
                let Some(v) = v.as_f64() else { continue };
                if ["id", "joint", "link"].contains(&name.as_str()) || d[name].is_object() {
                    continue;
                }
                let sigma = d["uncertainty"][name].as_f64();
                let shown = spacearm::report::findings::with_sigma(v, sigma);
                let truth_v = t_effect[name].as_f64().unwrap();
                // In the card: the value, its unit, then the truth.
                let beside = t.match_indices(&shown).any(|(i, _)| {
                    let after = &t[i + shown.len()..];
                    let end = after.char_indices().nth(24).map(|(k, _)| k).unwrap_or(after.len());
                    after[..end].contains(&format!("(truth {truth_v})"))
                });
                assert!(
                    beside,
                    "{e}: {id} {name} = {shown} not shown beside its truth {truth_v}"
                );
                // In the table: on the parameter's row, with the truth's column.
                let table = &f[f.find("<table").expect("the truth table")..];
                let row = table
                    .split("<tr>")
                    .find(|r| r.contains(&shown))
                    .unwrap_or_else(|| panic!("{e}: no table row holds {shown}"));
                assert!(
                    row.contains(&format!("<td>{truth_v}</td>")),
                    "{e}: row {row} lacks the truth {truth_v}"
                );
            }
        }
    }
    // The 1-DOF experiment locks joint 2: the truth's joint-2 effects are said to be unobservable.
    assert!(t.contains("— (joint locked)"));
}

#[test]
fn section_4_6_and_the_diagnosis_are_reconciled_in_the_same_numbers() {
    let findings = text(section("findings"));
    let reconcile = text(section("reconcile"));
    for e in ["1dof", "2dof", "thruster"] {
        // §4.6's own sentence quotes the best scale; the findings quote the same.
        let alt = text(section(&format!("alternate-{e}")));
        let at = alt.find("(the best, ").expect("§4.6 quotes its best scale") + "(the best, ".len();
        let scale = &alt[at..at + alt[at..].find(',').unwrap()];
        assert!(
            reconcile.contains(scale),
            "{e}: §4.6's scale {scale} not in the reconciliation"
        );
        assert!(
            findings.contains(&format!("best scale on them {scale}")),
            "{e}: {scale}"
        );
    }
    // The bundled runs' numbers reconcile: the page says so only when the
    // scale with the diagnosed friction and drag matches k_τ/nominal.
    assert!(
        findings.contains("The diagnosis stands: the torques read low."),
        "{findings}"
    );
    assert!(reconcile.contains("The two analyses agree"), "{reconcile}");
    assert!(reconcile.contains("data/clean, no effect"));
}

#[test]
fn the_thesis_pd_law_is_said_not_to_reproduce_the_joints() {
    let h = &out().html;
    assert!(
        !h.contains("while a PD law did"),
        "the thesis's claim is not repeated as a finding"
    );
    for e in ["1dof", "2dof", "thruster"] {
        let alt = text(section(&format!("alternate-{e}")));
        let at = alt
            .find("The thesis's PD law does not reproduce the recorded joints: it brings joint 1 within 10 % of its target after ")
            .unwrap_or_else(|| panic!("{e}: {alt}"));
        // "… after 0.11 s, where the recorded joint takes 0.46 s"
        let rest = &alt[at..];
        let nums: Vec<f64> = rest
            .split_whitespace()
            .filter_map(|w| w.trim_end_matches([',', '.']).parse::<f64>().ok())
            .take(4)
            .collect();
        // joint 1, 10 %, then the two times.
        let (pd, rec) = (nums[2], nums[3]);
        assert!(pd < 0.5 * rec, "{e}: PD law {pd} s against {rec} s recorded");
    }
}

#[test]
fn the_layout_fits_a_narrow_screen() {
    let h = &out().html;
    assert!(h.contains("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"));
    assert_eq!(
        h.matches("<table").count(),
        h.matches("<div class=\"scroll\"><table").count(),
        "every table scrolls inside its own box"
    );
    assert!(h.contains("img{max-width:100%"));
}

fn prepared_folder(dir: &str) -> spacearm::analysis::folder::FolderAnalysis {
    spacearm::analysis::folder::analyze_folder(
        &repo(dir),
        &Default::default(),
        &repo("params/abv.toml"),
        &Default::default(),
        true,
        &|| {},
    )
    .unwrap()
}

#[test]
fn figures_tell_the_runs_apart() {
    let fa = prepared_folder("data/2dof");
    for f in spacearm::plot::chapter4::figures(&fa) {
        assert_eq!(f.figure.runs.len(), fa.runs.len(), "{}", f.figure.stem);
        for p in &f.figure.panels {
            let mut runs: Vec<usize> = p.series.iter().filter_map(|s| s.run).collect();
            runs.sort();
            runs.dedup();
            assert_eq!(
                runs,
                (0..fa.runs.len()).collect::<Vec<_>>(),
                "{}: {}",
                f.figure.stem,
                p.title
            );
        }
    }
}

#[test]
fn vision_dropouts_have_a_legend_entry() {
    let settings = spacearm::integrate::folder::Settings {
        choices: vec![spacearm::integrate::folder::Choice::Pd],
        ..Default::default()
    };
    let fi = spacearm::integrate::folder::integrate_folder(
        &repo("data/1dof"),
        &Default::default(),
        &repo("params/abv.toml"),
        &settings,
        true,
        &|| {},
    )
    .unwrap();
    assert!(
        fi.runs.iter().any(|r| r.filled.iter().any(|x| *x)),
        "the bundled runs have dropouts"
    );
    let figs = spacearm::plot::alternate::figures(&fi);
    let base = figs.iter().find(|f| f.figure.stem == "base_position_pd").unwrap();
    assert!(base.figure.legend.iter().any(|(s, _)| *s == Style::Filled));
    assert!(
        base.figure.panels[0]
            .series
            .iter()
            .any(|s| s.style == Style::Filled && s.points.iter().any(|p| p.1.is_finite()))
    );
}
