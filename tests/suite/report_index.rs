//! The index page of `spacearm reproduce` as a reader meets it: the
//! findings first and linked, the data said to be simulated, the diagnosed
//! parameters beside the truth, §4.6 and the diagnosis reconciled in
//! numbers the page also prints elsewhere, and a layout that fits a narrow
//! screen. Also the figures' run shades and dropout legend.

use crate::support;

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

// ------------------------------------------------ one source for every number

/// A card of the findings, read back from the page: its title and its
/// items by their label ("Explained", "Not explained", …).
struct PageCard {
    title: String,
    items: Vec<(String, String)>,
}

impl PageCard {
    fn item(&self, label: &str) -> &str {
        &self
            .items
            .iter()
            .find(|(l, _)| l == label)
            .unwrap_or_else(|| panic!("{}: no item {label}", self.title))
            .1
    }
}

/// The cards of the findings, in page order.
fn page_cards() -> Vec<PageCard> {
    section("findings")
        .split("<div class=\"card\">")
        .skip(1)
        .map(|c| {
            let c = &c[..c.find("</div>").unwrap()];
            let title = text(&c[..c.find("</h3>").unwrap()]);
            let items = c
                .split("<li>")
                .skip(1)
                .map(|li| {
                    let t = text(&li[..li.find("</li>").unwrap()]);
                    let cut = t.find([':', ',']).unwrap_or(t.len());
                    (t[..cut].to_string(), t[cut..].to_string())
                })
                .collect();
            PageCard { title, items }
        })
        .collect()
}

/// The diagnosis JSON `reproduce` wrote for one folder.
fn diagnosis_json(key: &str) -> Value {
    let p = out().root.join(format!("diagnose/{key}/diagnosis.json"));
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// Every "X (limit L)" ratio a card states: a check listed under Not
/// explained is beyond its limit, or the item says why it still fails.
fn stated_ratios(s: &str) -> Vec<(f64, f64, String)> {
    let mut v = Vec::new();
    for part in s.split(';') {
        let Some(at) = part.find("(limit ") else { continue };
        let limit: f64 = part[at + 7..]
            .trim_start()
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let before = &part[..at];
        let num = before
            .split_whitespace()
            .rev()
            .find_map(|w| w.trim_end_matches(['σ', '×', ',']).parse::<f64>().ok())
            .unwrap_or(f64::NAN);
        v.push((num, limit, part.trim().to_string()));
    }
    v
}

/// The bundled half of the page-consistency test: for each experiment's
/// card, its stated counts and verdicts against the diagnosis JSON the
/// page was made from (the SPOT half is added by `spot_card_matches_json`
/// beside it, from the same helpers).
fn bundled_card_matches_json(card: &PageCard, key: &str, json: &Value) {
    let runs = json["fit"]["runs"].as_array().unwrap().len();
    assert!(
        card.title.contains(&format!("{runs} runs")),
        "{}: {runs} runs in the JSON",
        card.title
    );
    // Not explained: every failing nominal check, each beyond its limit
    // or saying what else fails.
    let not = card.item("Not explained");
    for (x, limit, part) in stated_ratios(not) {
        assert!(
            x > limit || part.contains(", but "),
            "{key}: `{part}` is listed as not explained but is within its limit"
        );
    }
    let explained = card.item("Explained");
    for c in json["fit"]["checks"].as_array().unwrap() {
        let what = c["what"].as_str().unwrap();
        let stem = what.trim_end_matches(" x").trim_end_matches(" y");
        let pass = c["pass"].as_bool().unwrap();
        let (here, there) = if pass { (explained, not) } else { (not, explained) };
        assert!(
            here.contains(stem),
            "{key}: check `{what}` (pass {pass}) missing from its item"
        );
        if !pass {
            assert!(!there.contains(what), "{key}: failing check `{what}` called explained");
        }
    }
    // Missing physics: one entry per parameter of the named effects, and
    // the sentence about what remains follows the JSON's unexplained list.
    let missing = card.item("Missing physics");
    let effects = json["effects"].as_array().unwrap();
    let params: usize = effects
        .iter()
        .map(|e| {
            e.as_object()
                .unwrap()
                .iter()
                .filter(|(k, v)| v.is_f64() && !["joint", "link"].contains(&k.as_str()))
                .count()
        })
        .sum();
    let entries = missing.split(". With them").next().unwrap().matches(" ± ").count();
    assert_eq!(entries, params, "{key}: {missing}");
    if !effects.is_empty() {
        let nothing_left = json["unexplained"].as_array().unwrap().is_empty();
        assert_eq!(
            missing.contains("nothing is left unexplained"),
            nothing_left,
            "{key}: {missing}"
        );
    }
    // Held-out runs: each channel that improves by 20 % or more, with the
    // JSON's percentage.
    let held = card.item("Held-out runs");
    for b in json["fit"]["accelerations_held_out"].as_array().unwrap() {
        let (before, after) = (b["before"].as_f64().unwrap(), b["after"].as_f64().unwrap());
        if after <= 0.8 * before {
            let pct = format!("{:+.0} %", 100.0 * (after - before) / before);
            assert!(held.contains(&pct), "{key}: {} {pct} not in `{held}`", b["channel"]);
        }
    }
}

#[test]
fn every_card_and_sentence_of_the_page_takes_its_numbers_from_the_json() {
    let keys = ["1dof", "2dof", "thruster"];
    let cards = page_cards();
    let jsons: Vec<Value> = keys.iter().map(|k| diagnosis_json(k)).collect();
    assert_eq!(cards.len(), keys.len());
    for ((card, key), json) in cards.iter().zip(keys).zip(&jsons) {
        bundled_card_matches_json(card, key, json);
    }
    // "In short": the held-out ranges are the JSON's, over every channel
    // (the improved ones, and the others beside them).
    let t = text(section("findings"));
    let short = &t[t.find("In short:").unwrap()..];
    let short = &short[..short.find("Against the truth").unwrap_or(short.len())];
    let (mut up, mut flat) = (Vec::new(), Vec::new());
    for j in &jsons {
        for b in j["fit"]["accelerations_held_out"].as_array().unwrap() {
            let (before, after) = (b["before"].as_f64().unwrap(), b["after"].as_f64().unwrap());
            let g = (100.0 * (before - after) / before).round();
            if after <= 0.8 * before {
                up.push(g)
            } else {
                flat.push(g)
            }
        }
    }
    // The range as the page prints it: "74–90 %", "-3 to 2 %", "2 %".
    let span = |v: &[f64]| {
        let z = |x: f64| if x == 0.0 { 0.0 } else { x };
        let lo = z(v.iter().copied().fold(f64::INFINITY, f64::min));
        let hi = z(v.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        if lo == hi {
            format!("{hi:.0} %")
        } else if lo < 0.0 {
            format!("{lo:.0} to {hi:.0} %")
        } else {
            format!("{lo:.0}–{hi:.0} %")
        }
    };
    assert!(!up.is_empty());
    assert!(short.contains(&format!("fall by {} for", span(&up))), "{short}");
    if !flat.is_empty() {
        assert!(short.contains(&format!("and by {} for", span(&flat))), "{short}");
    }
    let adequate = jsons.iter().all(|j| j["unexplained"].as_array().unwrap().is_empty());
    assert_eq!(
        short.contains("every physics check returns to its noise"),
        adequate,
        "{short}"
    );
    // §4.6 against the diagnosis: the clean runs' scale is measured in the
    // default reproduce too (it was "—" unless --data was given).
    let rec = section("reconcile");
    let table = rec
        .split("<table")
        .find(|t| t.contains("data/clean, no effect"))
        .expect("the reconciliation table");
    let table = &table[..table.find("</table>").unwrap()];
    for row in table.split("<tr>").skip(2) {
        let cells: Vec<String> = row.split("<td>").skip(1).map(text).collect();
        if cells.len() >= 3 {
            assert!(!cells[2].trim().starts_with('—'), "data/clean column empty: {cells:?}");
        }
    }
}

/// The SPOT half of the page-consistency test: the SPOT line of the
/// findings and the SPOT section say what the torque-free diagnosis JSON
/// says (one source: the JSON's `findings`), with the JSON's counts.
#[test]
fn spot_card_matches_json() {
    let json = diagnosis_json("spot");
    let findings: Vec<String> = json["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    assert!(findings.len() >= 2, "{findings:?}");
    // Page text and JSON strings compared with the same whitespace.
    let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let spot = squash(&text(section("spot")));
    for f in &findings {
        assert!(
            spot.contains(&squash(f)),
            "the SPOT section lacks the JSON's finding `{f}`"
        );
    }
    let top = squash(&text(section("findings")));
    assert!(
        top.contains(&squash(&findings[1])),
        "the findings' SPOT line is not the JSON's headline"
    );
    // The counts it states are the JSON's.
    let audit = &json["momentum_audit"];
    let audited = audit["audited"].as_u64().unwrap();
    let runs = audit["runs"].as_array().unwrap().len();
    assert!(
        findings[0].contains(&format!("{audited} of {runs} runs have arm motion to audit")),
        "{} against audited {audited} of {runs}",
        findings[0]
    );
    if let (Some(r), Some(s)) = (audit["ratio"].as_f64(), audit["ratio_sigma"].as_f64()) {
        let pooled = audit["pooled"]["runs"].as_array().unwrap().len();
        assert!(
            findings[1].contains(&format!("over {pooled} runs")),
            "{} against {pooled} pooled runs",
            findings[1]
        );
        // The ratio as printed, to the σ's first significant digits.
        let shown: Vec<f64> = findings[1]
            .split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .filter_map(|w| w.parse().ok())
            .collect();
        assert!(
            shown
                .windows(2)
                .any(|w| (w[0] - r).abs() <= 0.5 * w[1].max(1e-4) && (w[1] / s - 1.0).abs() < 0.2),
            "{} against {r} ± {s}",
            findings[1]
        );
    }
    // Three real runs are too few to name anything: the JSON names nothing
    // and no sentence says "Found:" for a vehicle parameter.
    assert!(json["effects"].as_array().unwrap().is_empty(), "{}", json["effects"]);
    assert!(!spot.contains("Found: mass_error") && !spot.contains("Found: inertia_error"));
}
