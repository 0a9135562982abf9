//! The thesis study's report: `report.md` with the first-notch table, the experimental
//! comparison, every finding with its verdict and evidence, and the figures it links (SVG and
//! PNG, in the spirit of Figs 6-3/6-12, 6-10/6-11, 6-21/6-22, 6-28 and 6-29/6-30). Reads a
//! [`Study`]; computes nothing of its own beyond arranging numbers.

use std::fmt::Write as _;
use std::path::Path;

use super::plot::{PlotError, PlotSpec, Series, line_plot};
use crate::model::load_path_order;
use crate::study::{ScenarioResult, Study};

/// Figures of the report: (file stem, caption).
pub const FIGURES: [(&str, &str); 8] = [
    (
        "first_notch_load_path",
        "First-notch frequency along the load path, per scenario (cf. Figs 6-3, 6-12)",
    ),
    (
        "drive_update",
        "Drive spectrum, first vs last loop, control at 8 (cf. Fig 6-10)",
    ),
    (
        "control_vs_reference",
        "Control spectrum C^E of the last loop vs reference and alarm band, control at 8 (cf. Fig 6-11)",
    ),
    (
        "mass_effect_2",
        "|H| of channel 2 re 8 with no mass, 56 lb and 112 lb (cf. Figs 6-21, 6-22)",
    ),
    (
        "mass_effect_5",
        "|H| of channel 5 re 8 with no mass, 56 lb and 112 lb (cf. Figs 6-21, 6-22)",
    ),
    (
        "pin_joint",
        "|H| of channels C and 2 re 8 with the pin joint at 80, 100 and 120 % (cf. Fig 6-28)",
    ),
    (
        "time_response",
        "Acceleration at channel 2 under each run's final drive, slide-and-bang vs linear joint (cf. Figs 6-29, 6-30)",
    ),
    (
        "control_locations",
        "Control error (rms dB over the lines) per loop, control at 8, 5 and 2 (§6.5.1)",
    ),
];

fn plot_both(dir: &Path, stem: &str, spec: &PlotSpec, series: &[Series]) -> Result<(), PlotError> {
    let series: Vec<Series> = series
        .iter()
        .filter(|s| s.y.iter().any(|v| v.is_finite()))
        .cloned()
        .collect();
    for ext in ["svg", "png"] {
        line_plot(&dir.join(format!("{stem}.{ext}")), spec, &series)?;
    }
    Ok(())
}

fn hz_series(label: &str, s: &ScenarioResult, ch: &str) -> Option<Series> {
    let frf = &s.frf;
    let c = frf.channel(ch)?;
    Some(Series {
        label: label.to_string(),
        x: frf.frequency_hz.clone(),
        y: c.magnitude(),
    })
}

fn loglog(title: &str, y: &str) -> PlotSpec {
    PlotSpec {
        title: title.into(),
        x_label: "Frequency (Hz)".into(),
        y_label: y.into(),
        log_x: true,
        log_y: true,
        ..PlotSpec::default()
    }
}

/// Write the figures of [`FIGURES`] into `dir` (those whose scenarios exist).
///
/// # Errors
/// [`PlotError`] from drawing or writing.
pub fn write_figures(dir: &Path, study: &Study) -> Result<(), PlotError> {
    // Load path.
    let path_order = ["A", "G", "C", "E", "2", "5"];
    let series: Vec<Series> = study
        .scenarios
        .iter()
        .map(|s| Series {
            label: s.scenario.name.clone(),
            x: (1..=path_order.len()).map(|i| i as f64).collect(),
            y: path_order
                .iter()
                .map(|c| {
                    s.first_notch_hz
                        .get(*c)
                        .copied()
                        .flatten()
                        .unwrap_or(f64::NAN)
                })
                .collect(),
        })
        .collect();
    plot_both(
        dir,
        "first_notch_load_path",
        &PlotSpec {
            title: "First notch along the load path".into(),
            x_label: "Load path position: 1 A (shaker), 2 G, 3 C (fixture), 4 E (driver bar), 5 table 2, 6 table 5".into(),
            y_label: "First notch (Hz)".into(),
            x_range: Some((0.8, 6.2)),
            ..PlotSpec::default()
        },
        &series,
    )?;

    if let Some(b) = study.get("baseline") {
        let r = &b.run;
        let fr = &r.frequency_hz;
        let main: Vec<usize> = (0..r.loops.len())
            .filter(|&i| !r.loops[i].pretest)
            .collect();
        if let (Some(&i0), Some(&i1)) = (main.first(), main.last()) {
            plot_both(
                dir,
                "drive_update",
                &loglog(
                    "Drive spectrum, control at 8: first vs last loop",
                    "PSD (g²/Hz)",
                ),
                &[
                    Series {
                        label: format!(
                            "loop {} ({:+.0} dB)",
                            r.loops[i0].index, r.loops[i0].level_db
                        ),
                        x: fr.clone(),
                        y: r.history[i0].drive.clone(),
                    },
                    Series {
                        label: format!(
                            "loop {} ({:+.0} dB)",
                            r.loops[i1].index, r.loops[i1].level_db
                        ),
                        x: fr.clone(),
                        y: r.history[i1].drive.clone(),
                    },
                ],
            )?;
            let g = 10f64.powf(r.loops[i1].level_db / 10.0);
            let band = |db: f64| -> Vec<f64> {
                r.reference_g2hz
                    .iter()
                    .map(|v| v * g * 10f64.powf(db / 10.0))
                    .collect()
            };
            plot_both(
                dir,
                "control_vs_reference",
                &loglog(
                    "Control vs reference, control at 8, last loop",
                    "PSD (g²/Hz)",
                ),
                &[
                    Series {
                        label: "control C^E (8)".into(),
                        x: fr.clone(),
                        y: r.control_g2hz.clone(),
                    },
                    Series {
                        label: "reference".into(),
                        x: fr.clone(),
                        y: band(0.0),
                    },
                    Series {
                        label: "alarm +3 dB".into(),
                        x: fr.clone(),
                        y: band(3.0),
                    },
                    Series {
                        label: "alarm -3 dB".into(),
                        x: fr.clone(),
                        y: band(-3.0),
                    },
                ],
            )?;
        }
        for ch in ["2", "5"] {
            let mut v = vec![];
            v.extend(hz_series("no mass", b, ch));
            for name in [
                "mass-56lb-2-5",
                "mass-112lb-2-5",
                "mass-56lb-5-8",
                "mass-112lb-5-8",
            ] {
                if let Some(s) = study.get(name) {
                    v.extend(hz_series(&s.scenario.description, s, ch));
                }
            }
            plot_both(
                dir,
                &format!("mass_effect_{ch}"),
                &loglog(
                    &format!("Channel {ch} re control 8: test masses"),
                    "|H| (g/g)",
                ),
                &v,
            )?;
        }
        let mut v = vec![];
        for ch in ["C", "2"] {
            for (name, label) in [
                ("pin-80", "80 %"),
                ("baseline", "100 %"),
                ("pin-120", "120 %"),
            ] {
                if let Some(s) = study.get(name) {
                    v.extend(hz_series(&format!("{ch}, pin joint {label}"), s, ch));
                }
            }
        }
        plot_both(
            dir,
            "pin_joint",
            &loglog(
                "Pin-joint stiffness ±20 %: channels C and 2 re 8",
                "|H| (g/g)",
            ),
            &v,
        )?;
        let mut v = vec![];
        for (name, label) in [
            ("baseline", "linear joint"),
            ("slide-bang", "slide-and-bang joint"),
        ] {
            if let Some(t) = study.get(name).and_then(|s| s.response.as_ref()) {
                v.push(Series {
                    label: format!("{label}, channel {}", t.channel),
                    x: t.time_s.iter().map(|x| x * 1000.0).collect(),
                    y: t.accel_g.clone(),
                });
            }
        }
        if !v.is_empty() {
            plot_both(
                dir,
                "time_response",
                &PlotSpec {
                    title: "Channel 2 acceleration under the final drive of each run".into(),
                    x_label: "Time (ms)".into(),
                    y_label: "Acceleration (g)".into(),
                    ..PlotSpec::default()
                },
                &v,
            )?;
        }
    }
    let mut v = vec![];
    for name in ["baseline", "control-5", "control-2"] {
        if let Some(s) = study.get(name) {
            let main: Vec<_> = s.run.loops.iter().filter(|l| !l.pretest).collect();
            v.push(Series {
                label: format!("control at {}", s.scenario.control),
                x: main.iter().map(|l| l.index as f64).collect(),
                y: main.iter().map(|l| l.error_rms_db).collect(),
            });
        }
    }
    plot_both(
        dir,
        "control_locations",
        &PlotSpec {
            title: "Control error per loop by control location".into(),
            x_label: "Loop".into(),
            y_label: "rms control error (dB)".into(),
            ..PlotSpec::default()
        },
        &v,
    )?;
    Ok(())
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.prec$}"))
}

/// The markdown text of `report.md`.
pub fn markdown(study: &Study) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Thesis study: {}\n", study.model_title);
    let _ = writeln!(
        s,
        "`slipsim study thesis`: the configurations of chapter 6 of the thesis, each with its closed-form transfer functions (10–2000 Hz at 1 Hz, relative to its control channel) and its closed-loop run ({:.0} s at full level, Table 4.4 controller). Base seed {}; {} scenarios in {:.1} s wall.\n",
        study.duration_s,
        study.seed,
        study.scenarios.len(),
        study.wall_s
    );
    let _ = writeln!(s, "## Scenarios\n");
    let _ = writeln!(
        s,
        "| scenario | description | run | loops | loops to tolerance | final drive (g rms) | final control error rms (dB) |\n|---|---|---|---|---|---|---|"
    );
    for r in &study.scenarios {
        let last = r.run.loops.iter().rev().find(|l| !l.pretest);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.scenario.name,
            r.scenario.description,
            match r.run.status {
                crate::control::Status::Complete => "complete",
                crate::control::Status::Aborted => "**aborted**",
            },
            r.run.loops.iter().filter(|l| !l.pretest).count(),
            r.run
                .loops_to_tolerance
                .map_or("never".into(), |v| v.to_string()),
            opt(last.map(|l| l.drive_rms_g), 3),
            opt(last.map(|l| l.error_rms_db), 2),
        );
    }
    let _ = writeln!(
        s,
        "\nAbort reasons: {}\n",
        study
            .scenarios
            .iter()
            .filter(|r| r.run.status == crate::control::Status::Aborted)
            .map(|r| format!("{}: {}", r.scenario.name, r.run.reason))
            .collect::<Vec<_>>()
            .join("; ")
    );

    let _ = writeln!(s, "## First notch, Hz (channel × scenario)\n");
    let _ = writeln!(
        s,
        "Relative to each scenario's control channel (`ctl` = the control channel itself; `–` = no notch in the band). Test-mass nodes in the last row.\n"
    );
    let mut head = String::from("| channel |");
    let mut sep = String::from("|---|");
    for r in &study.scenarios {
        let _ = write!(head, " {} |", r.scenario.name);
        sep.push_str("---|");
    }
    let _ = writeln!(s, "{head}\n{sep}");
    let names: Vec<String> = study
        .scenarios
        .first()
        .map(|r| r.first_notch_hz.keys().cloned().collect())
        .unwrap_or_default();
    for ch in load_path_order(&names) {
        let mut row = format!("| {ch} |");
        for r in &study.scenarios {
            let cell = if r.scenario.control == ch {
                "ctl".to_string()
            } else {
                opt(r.first_notch_hz.get(&ch).copied().flatten(), 1)
            };
            let _ = write!(row, " {cell} |");
        }
        let _ = writeln!(s, "{row}");
    }
    let mut row = String::from("| test mass |");
    for r in &study.scenarios {
        let cell = r.mass.as_ref().map_or(String::new(), |m| {
            format!("{} ({})", opt(m.first_notch_hz, 1), m.name)
        });
        let _ = write!(row, " {cell} |");
    }
    let _ = writeln!(s, "{row}\n");

    let _ = writeln!(
        s,
        "## Against the measured first notches (control at 8, no mass)\n"
    );
    let _ = writeln!(
        s,
        "The values the thesis states in words (its plots are lost); the error is against the middle of a stated range.\n\n| channel | thesis (Hz) | model (Hz) | error |\n|---|---|---|---|"
    );
    for e in &study.experiment {
        let thesis = if e.experiment_hz.0 == e.experiment_hz.1 {
            format!("≈ {:.0}", e.experiment_hz.0)
        } else {
            format!("≈ {:.0}–{:.0}", e.experiment_hz.0, e.experiment_hz.1)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            e.channel,
            thesis,
            opt(e.model_hz, 1),
            e.error_pct.map_or("–".into(), |v| format!("{v:+.1} %"))
        );
    }

    let _ = writeln!(s, "\n## Findings of §6 and §7.1\n");
    for f in &study.findings {
        let _ = writeln!(
            s,
            "### {} ({})\n\n{}\n\n**Verdict: {}.** {}\n",
            f.id,
            f.section,
            f.statement,
            f.verdict.as_str(),
            f.evidence
        );
    }
    let _ = writeln!(s, "## Figures\n");
    for (stem, caption) in FIGURES {
        let _ = writeln!(
            s,
            "![{caption}]({stem}.png)\n\n{caption} ([SVG]({stem}.svg))\n"
        );
    }
    let _ = writeln!(
        s,
        "## Notes\n\n- The 112 lb case is the two stacked 56 lb plates as one 112 lb node on the same two k_85/c_85 springs (the damping of the mass springs is not given; c_85 is used).\n- The slide-and-bang gap follows the thesis's rule (half the peak joint deflection the linear model predicts at the test level), not its number.\n- The time responses drive each run's model with a fresh random-phase realisation of that run's final drive spectrum (same seed rule), without the drive filter."
    );
    s
}

/// Write `report.md` and every figure into `dir`.
///
/// # Errors
/// [`PlotError`] from drawing or writing.
pub fn write_report(dir: &Path, study: &Study) -> Result<(), PlotError> {
    write_figures(dir, study)?;
    let path = dir.join("report.md");
    crate::io::write_atomic(&path, markdown(study).as_bytes())
        .map_err(|source| PlotError::Io { path, source })
}
