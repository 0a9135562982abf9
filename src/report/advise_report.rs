//! The placement advisor's page (`advise --out DIR` / `--report FILE`, issue #23): one
//! self-contained HTML file (see [`super::html`]) with the header, the recommendation and its
//! reasons (the advisor's own sentences, [`crate::study::advise::explain`], each carrying the
//! numbers it rests on), the ranked candidates with their objective values, margins, near ties
//! and reasons, the infeasible ones with why, the closed-loop verification when it ran, and a
//! plot of the objective by rank.
//!
//! Units: input deviations in dB re the reference, frequencies in Hz, armature acceleration in
//! g rms, force in lbf rms, margins in % of the rating. Reads an [`Advice`]; computes nothing.

use std::fmt::Write as _;

use super::html::{ReportMeta, esc, figure, num, page_end, page_start, table};
use super::plot::{HLine, Legend, PlotError, PlotSpec, Series};
use crate::control::{Status, Strategy};
use crate::study::advise::{Advice, Candidate, NEAR_TIE_DB, OUT_DB, Verification};

fn strategy_word(s: Strategy) -> &'static str {
    match s {
        Strategy::Single => "single",
        Strategy::Average => "average",
        Strategy::Maximum => "maximum",
    }
}

fn row(rank: usize, c: &Candidate) -> Vec<String> {
    let f = &c.input;
    vec![
        num(format!("{rank}{}", if c.near_tie { " *" } else { "" })),
        esc(&c.specimen),
        esc(&c.control.join(", ")),
        strategy_word(c.strategy).into(),
        num(format!("{:.2}", f.rms_db)),
        num(format!("{:.1}", f.outside_pct)),
        num(format!("{:+.1} @ {:.0}", f.worst_db, f.worst_hz)),
        num(format!("{:+.1}", f.over_db)),
        num(format!("{:+.1}", f.under_db)),
        num(c.separation.map_or("–".to_string(), |d| d.to_string())),
        num(c
            .first_notch_hz
            .zip(c.first_notch_depth_db)
            .map_or("none".to_string(), |(f, d)| format!("{f:.0} Hz, {d:.0} dB"))),
        num(format!("{:.2}", c.drive_rms_g)),
        num(format!("{:.0}", c.force_rms_lbf)),
        if c.feasible {
            c.closest_limit
                .as_ref()
                .map_or("feasible".to_string(), |(w, m)| {
                    format!("feasible; closest limit {} (margin {m:.0} %)", esc(w))
                })
        } else {
            format!("<b>infeasible</b>: {}", esc(&c.reason))
        },
    ]
}

const HEAD: [&str; 14] = [
    "rank (* near tie)",
    "specimen",
    "control",
    "strategy",
    "input rms deviation (dB)",
    "lines outside ±3 dB (%)",
    "worst line (dB @ Hz)",
    "largest over-test (dB)",
    "largest under-test (dB)",
    "control–specimen separation (grid steps)",
    "first notch of the control",
    "armature acceleration (g rms)",
    "shaker force (lbf rms)",
    "status",
];

/// The objective by rank: the specimen's input rms deviation of every candidate, feasible and
/// infeasible apart, with the near-tie line.
pub fn objective_plot(advice: &Advice) -> (PlotSpec, Vec<Series>) {
    let pick = |feasible: bool| -> (Vec<f64>, Vec<f64>) {
        advice
            .candidates
            .iter()
            .enumerate()
            .filter(|(_, c)| c.feasible == feasible)
            .map(|(i, c)| ((i + 1) as f64, c.input.rms_db))
            .unzip()
    };
    let (fx, fy) = pick(true);
    let (ix, iy) = pick(false);
    let mut series = vec![];
    if !fx.is_empty() {
        series.push(Series {
            label: "feasible candidates: specimen input rms deviation (dB)".into(),
            x: fx,
            y: fy,
        });
    }
    if !ix.is_empty() {
        series.push(Series {
            label: "infeasible candidates: specimen input rms deviation (dB)".into(),
            x: ix,
            y: iy,
        });
    }
    let spec = PlotSpec {
        title: "The objective by rank (lower is a truer input)".into(),
        x_label: "Rank".into(),
        y_label: "Specimen input rms deviation from the reference (dB)".into(),
        bands: advice
            .best_feasible_rms_db
            .map(|b| HLine {
                y: b + NEAR_TIE_DB,
                label: format!("near-tie edge: best feasible + {NEAR_TIE_DB} dB"),
            })
            .into_iter()
            .collect(),
        size: (1000, 480),
        legend: Legend::UpperLeft,
        ..PlotSpec::default()
    };
    (spec, series)
}

/// The whole page. `explain` is the advisor's explanation (one paragraph per line), `top` the
/// rows of the ranked table, `verification` the closed-loop runs if any.
///
/// # Errors
/// A plot that cannot be rendered ([`PlotError`]).
pub fn advise_html(
    meta: &ReportMeta,
    title: &str,
    advice: &Advice,
    explain: &str,
    top: usize,
    verification: Option<&[Verification]>,
) -> Result<String, PlotError> {
    let feasible = advice.candidates.iter().filter(|c| c.feasible).count();
    let mut h = page_start(
        &format!("Placement advice — {title}"),
        meta,
        &[
            (
                "specimen",
                format!(
                    "{:.1} kg ({:.1} lb), mount resonance {:.0} Hz on its springs with the table held",
                    advice.specimen_mass_kg,
                    advice.specimen_mass_kg / crate::units::LB,
                    advice.mount_resonance_hz
                ),
            ),
            (
                "reference",
                format!(
                    "{:.3} Grms over the control lines; objective over {} band lines",
                    advice.reference_grms, advice.band_lines
                ),
            ),
            ("drive", meta.shaker.clone()),
        ],
    );
    let _ = write!(
        h,
        "<section><h2>Recommendation</h2><div class=\"verdict{}\">",
        if feasible == 0 { " aborted" } else { "" }
    );
    match &advice.recommendation {
        Some(r) => {
            let _ = write!(
                h,
                "<b>Specimen at {}, control at {} ({})</b>",
                esc(&r.specimen),
                esc(&r.control.join(", ")),
                strategy_word(r.strategy)
            );
        }
        None => h.push_str("<b>No feasible placement</b>"),
    }
    let _ = write!(
        h,
        ": {} candidates evaluated, {feasible} feasible.</div>",
        advice.candidates.len()
    );
    for p in explain.lines().filter(|l| !l.trim().is_empty()) {
        let _ = write!(h, "<p>{}</p>", esc(p));
    }
    h.push_str("</section>\n<section><h2>Ranking</h2>");
    let _ = write!(
        h,
        "<p>Ranked by the specimen's input: the rms over the band's lines of the deviation of its attachment's PSD from the reference (dB; lower is better). Feasible candidates first; * marks a near tie (within {NEAR_TIE_DB} dB of the best feasible), where control on or next to the specimen ranks first. “Lines outside” counts lines beyond ±{OUT_DB} dB.</p>"
    );
    let ranked: Vec<Vec<String>> = advice
        .candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.feasible)
        .take(top)
        .map(|(i, c)| row(i + 1, c))
        .collect();
    if ranked.is_empty() {
        h.push_str("<p class=\"none\">No feasible candidate.</p>");
    } else {
        h.push_str(&table(&HEAD, &ranked));
        if feasible > top {
            let _ = write!(
                h,
                "<p>… and {} more feasible candidates (<code>--top</code> or <code>--json</code> lists them).</p>",
                feasible - top
            );
        }
    }
    h.push_str("</section>\n<section><h2>Infeasible candidates</h2>");
    let bad: Vec<(usize, &Candidate)> = advice
        .candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.feasible)
        .collect();
    let shown = top.max(10);
    if bad.is_empty() {
        h.push_str("<p class=\"none\">None: every candidate is feasible.</p>");
    } else {
        let rows: Vec<Vec<String>> = bad.iter().take(shown).map(|(i, c)| row(i + 1, c)).collect();
        h.push_str(&table(&HEAD, &rows));
        if bad.len() > shown {
            let _ = write!(
                h,
                "<p>… and {} more (<code>--json</code> lists every candidate).</p>",
                bad.len() - shown
            );
        }
    }
    h.push_str("</section>\n<section><h2>Closed-loop verification</h2>");
    match verification {
        None | Some([]) => h.push_str(
            "<p class=\"none\">Not run (<code>--verify N</code> runs the closed-loop test for the top N).</p>",
        ),
        Some(v) => {
            let rows: Vec<Vec<String>> = v
                .iter()
                .map(|r| {
                    vec![
                        esc(&r.specimen),
                        esc(&r.control.join(", ")),
                        strategy_word(r.strategy).into(),
                        match r.status {
                            Status::Complete => "complete".to_string(),
                            Status::Aborted => "<b>aborted</b>".to_string(),
                            Status::Interrupted => "<b>interrupted</b>".to_string(),
                        },
                        esc(&r.reason),
                        num(r
                            .loops_to_tolerance
                            .map_or("never".to_string(), |l| l.to_string())),
                        num(format!("{:.2}", r.drive_rms_g)),
                        num(format!("{:+.1}", r.final_level_db)),
                        num(format!("{:.0}", r.duration_s)),
                    ]
                })
                .collect();
            h.push_str(&table(
                &[
                    "specimen",
                    "control",
                    "strategy",
                    "run",
                    "why it ended",
                    "loops to tolerance",
                    "drive (g rms)",
                    "final level (dB)",
                    "test time at full level (s)",
                ],
                &rows,
            ));
        }
    }
    h.push_str("</section>\n<section><h2>The objective by rank</h2>");
    let (spec, series) = objective_plot(advice);
    if series.is_empty() {
        h.push_str("<p class=\"none\">No candidate to plot.</p>");
    } else {
        h.push_str(&figure(&spec, &series, "")?);
    }
    h.push_str("</section>\n");
    h.push_str(&page_end());
    Ok(h)
}
