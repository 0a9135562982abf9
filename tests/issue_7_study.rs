//! Issue 7: `slipsim study thesis`. Parallel output equals serial output; the verdicts follow
//! from the numbers in study.json (recomputed here, not written down); bad input writes nothing.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{file_count, slipsim, temp_dir};
use serde_json::Value;

/// A short test so the study stays fast; the findings that need long runs are checked for
/// consistency, not for a particular verdict.
const SHORT: &str = "3s";
const SEED: &str = "7";

fn run_study(name: &str, serial: bool) -> PathBuf {
    let dir = temp_dir(name);
    let out = dir.join("out");
    let mut args = vec![
        "study",
        "thesis",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        SHORT,
        "--seed",
        SEED,
        "--quiet",
    ];
    if serial {
        args.push("--serial");
    }
    let o = slipsim(&args);
    assert!(
        o.status.success(),
        "study failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn parallel_out() -> &'static Path {
    static OUT: OnceLock<PathBuf> = OnceLock::new();
    OUT.get_or_init(|| run_study("parallel", false))
}

fn read_json(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap()
}

fn strip_wall(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.remove("wall_s");
            m.values_mut().for_each(strip_wall);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_wall),
        _ => {}
    }
}

fn finding<'a>(j: &'a Value, id: &str) -> &'a Value {
    j["findings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["id"] == id)
        .unwrap_or_else(|| panic!("finding {id} missing"))
}

fn notch(j: &Value, scenario: &str, ch: &str) -> Option<f64> {
    j["scenarios"][scenario]["first_notch_hz"][ch].as_f64()
}

#[test]
fn parallel_equals_serial() {
    let mut p = read_json(parallel_out());
    let mut s = read_json(&run_study("serial", true));
    strip_wall(&mut p);
    strip_wall(&mut s);
    assert_eq!(p, s, "parallel and serial study.json differ");
}

#[test]
fn outputs_exist() {
    let out = parallel_out();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for (stem, _) in slipsim::report::study_report::FIGURES {
        for ext in ["svg", "png"] {
            let f = out.join(format!("{stem}.{ext}"));
            assert!(f.exists(), "figure {} missing", f.display());
        }
        assert!(
            md.contains(&format!("({stem}.png)")),
            "report does not link {stem}"
        );
    }
    let j = read_json(out);
    for name in slipsim::study::thesis_scenarios().iter().map(|s| &s.name) {
        let sc = &j["scenarios"][name];
        assert!(sc["run"]["status"].is_string(), "{name}: no run status");
        assert!(sc["first_notch_hz"].is_object(), "{name}: no first notches");
    }
}

#[test]
fn verdicts_follow_from_the_numbers() {
    let j = read_json(parallel_out());

    // First notch rises outboard: recompute the order.
    let order = ["A", "G", "C", "E", "2", "5"];
    let vals: Vec<f64> = order
        .iter()
        .map(|c| notch(&j, "baseline", c).unwrap_or(f64::NAN))
        .collect();
    let rises = vals.windows(2).all(|w| w[0] < w[1]);
    let f = finding(&j, "first-notch-rises-outboard");
    assert_eq!(f["verdict"], if rises { "holds" } else { "does not hold" });
    for (c, v) in order.iter().zip(&vals) {
        let s = format!("{c} {v:.1} Hz");
        assert!(
            f["evidence"].as_str().unwrap().contains(&s),
            "evidence lacks `{s}`: {}",
            f["evidence"]
        );
    }

    // Masses lower the inboard notches: A..F for 2–5, plus row 1–3 for 5–8.
    let base_in = ["A", "B", "K", "G", "H", "L", "C", "D", "E", "F"];
    let mut lower = true;
    let mut heavier = true;
    for (pair, rows) in [("2-5", vec![]), ("5-8", vec!["1", "2", "3"])] {
        for ch in base_in.iter().chain(rows.iter()) {
            let (Some(f0), Some(f1), Some(f2)) = (
                notch(&j, "baseline", ch),
                notch(&j, &format!("mass-56lb-{pair}"), ch),
                notch(&j, &format!("mass-112lb-{pair}"), ch),
            ) else {
                continue;
            };
            lower &= f1 < f0 && f2 < f0;
            heavier &= f2 < f1;
        }
    }
    let v = |b: bool| if b { "holds" } else { "does not hold" };
    assert_eq!(
        finding(&j, "masses-lower-inboard-notches")["verdict"],
        v(lower)
    );
    assert_eq!(
        finding(&j, "heavier-mass-lowers-more")["verdict"],
        v(heavier)
    );

    // Outboard placement: the mass node's first notch.
    let mut higher = true;
    for lb in ["56lb", "112lb"] {
        let i = j["scenarios"][format!("mass-{lb}-2-5")]["mass"]["first_notch_hz"].as_f64();
        let o = j["scenarios"][format!("mass-{lb}-5-8")]["mass"]["first_notch_hz"].as_f64();
        higher &= matches!((i, o), (Some(i), Some(o)) if o > i);
        let ev = finding(&j, "outboard-mass-higher-notch")["evidence"]
            .as_str()
            .unwrap()
            .to_string();
        for x in [i, o].into_iter().flatten() {
            assert!(
                ev.contains(&format!("{x:.1} Hz")),
                "evidence lacks {x:.1}: {ev}"
            );
        }
    }
    assert_eq!(
        finding(&j, "outboard-mass-higher-notch")["verdict"],
        v(higher)
    );

    // Pin joint ±20 %: table channels within 0.5 %.
    let mut tmax = 0.0f64;
    for sc in ["pin-80", "pin-120"] {
        for ch in ["1", "2", "3", "4", "5", "6", "7", "9"] {
            if let (Some(a), Some(b)) = (notch(&j, "baseline", ch), notch(&j, sc, ch)) {
                tmax = tmax.max((100.0 * (b - a) / a).abs());
            }
        }
    }
    let f = finding(&j, "pin-joint-table-unchanged");
    assert_eq!(f["verdict"], v(tmax <= 0.5));
    let got = f["numbers"]["table.max_abs_shift_pct"].as_f64().unwrap();
    assert!((got - tmax).abs() <= 1e-9 * (1.0 + tmax), "{got} vs {tmax}");

    // Control at 2 aborts before full level.
    let r2 = &j["scenarios"]["control-2"]["run"];
    let aborts = r2["status"] == "aborted" && r2["full_level_reached"] == false;
    assert_eq!(finding(&j, "control-at-2-aborts")["verdict"], v(aborts));

    // Control at 5 slower: loops to tolerance.
    let lt = |s: &str| j["scenarios"][s]["run"]["loops_to_tolerance"].as_u64();
    let slower = match (lt("control-5"), lt("baseline")) {
        (Some(a), Some(b)) => a > b,
        (None, Some(_)) => true,
        _ => false,
    };
    assert_eq!(finding(&j, "control-at-5-slower")["verdict"], v(slower));

    // Slide-and-bang: loops out of tolerance at full level.
    let run = |s: &str, k: &str| j["scenarios"][s]["run"][k].as_u64().unwrap();
    let (os, ol, ss) = (
        run("slide-bang", "full_level_loops_out_of_tolerance"),
        run("baseline", "full_level_loops_out_of_tolerance"),
        run("slide-bang", "tolerance_switches"),
    );
    let jumps = run("slide-bang", "full_level_loops") > 0 && os > ol && ss >= 2;
    assert_eq!(
        finding(&j, "nonlinear-joint-tolerance-jumps")["verdict"],
        v(jumps)
    );

    assert_eq!(
        finding(&j, "rocking-modes")["verdict"],
        "not checkable in an x-only model"
    );
    // Every experimental error is the computed one.
    for e in j["experiment"].as_array().unwrap() {
        let ch = e["channel"].as_str().unwrap();
        let (lo, hi) = (
            e["experiment_hz"][0].as_f64().unwrap(),
            e["experiment_hz"][1].as_f64().unwrap(),
        );
        let m = notch(&j, "baseline", ch).unwrap();
        let want = 100.0 * (m - 0.5 * (lo + hi)) / (0.5 * (lo + hi));
        assert!(
            (e["error_pct"].as_f64().unwrap() - want).abs() < 1e-9,
            "{ch}"
        );
    }
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = temp_dir("bad");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let cases: [&[&str]; 3] = [
        &["study", "thesis", "/nonexistent/table.toml", "--out", o],
        &["study", "thesis", "--duration", "-3s", "--out", o],
        &["study", "thesis", "--duration", "abc", "--out", o],
    ];
    for args in cases {
        let r = slipsim(args);
        assert_eq!(
            r.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        assert_eq!(file_count(&out), 0, "{args:?} wrote files");
    }
}
