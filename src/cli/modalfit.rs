//! `slipsim modalfit`: modes from measured drive-referenced FRFs (numerics in
//! [`slipsim::modal::ident`], input in [`slipsim::io::modalfrf`]): LSCF stabilization diagram,
//! automatic pole selection, output-error refinement, LSFD shapes with residuals, circle fit for
//! comparison, MAC, synthesized FRFs; JSON, CSV, UFF58 and SVG/PNG out.
//!
//! Everything is validated and computed before anything is written; the output directory gets
//! `modes.json`, `modes.csv`, `mac.csv`, `shapes.uff` (dataset 55, the shapes of the FRFs of the
//! first reference; node numbers in `modes.json`), `synthesized.csv`, `synthesized.uff`,
//! `stabilization.svg`/`.png` and `synthesis.svg`/`.png`.

use std::f64::consts::PI;
use std::path::PathBuf;

use serde::Serialize;

use super::common::to_json;
use super::error::{CliError, CliResult, bad, bad_msg, failed, failed_msg};
use slipsim::frf::c64;
use slipsim::io::modalfrf::{self, MeasuredFrfs, Quantity, ReadOptions, ReferenceKind};
use slipsim::io::table::{Column, Number, Table, TableFormat};
use slipsim::math;
use slipsim::modal::ident::{
    FrfData, IdentError, IdentParams, Identification, PoleStatus, RefineParams, Weighting,
    identify, mac, mac_matrix,
};
use slipsim::report::stabilization_plot::stabilization_plot;
use slipsim::report::{Legend, PlotSpec, Series, line_plot};

/// LSCF weighting on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WeightingArg {
    /// 1/|H| per line (relative errors; noise proportional to |H|).
    InverseMagnitude,
    /// One weight per FRF (1/rms): additive noise.
    Uniform,
}

/// Arguments of `slipsim modalfit`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModalfitArgs {
    /// Measured FRFs: UFF58 (function type, response and reference records) or CSV
    /// (`frequency_hz`, then `<response>/<reference>:<quantity>:re|im|mag|phase_deg` columns).
    pub measured: PathBuf,
    /// Band to identify in, Hz, as LO:HI. Default: all lines.
    #[arg(long, value_name = "LO:HI")]
    pub band: Option<String>,
    /// Highest model order of the stabilization diagram (even orders from 2).
    #[arg(long, default_value_t = 60)]
    pub order: usize,
    /// Drive labels: acceleration ratios are accepted only relative to one of these.
    #[arg(long, default_value = "A,B", value_delimiter = ',')]
    pub drive: Vec<String>,
    /// LSCF and LSFD weighting.
    #[arg(long, value_enum, default_value = "inverse-magnitude")]
    pub weighting: WeightingArg,
    /// Keep the LSCF poles (skip the output-error refinement).
    #[arg(long, conflicts_with = "refine")]
    pub no_refine: bool,
    /// Refine the poles also on FRFs per volt or per amp (by default their LSCF poles are
    /// kept: see the README).
    #[arg(long)]
    pub refine: bool,
    /// Compare with a model's base-driven modes in the band: which are identifiable (excited by
    /// the drive), which identified mode matches each (MAC). `default` for the embedded model.
    #[arg(long, value_name = "FILE|default")]
    pub model: Option<PathBuf>,
    /// Directory for the result files.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// JSON on standard output instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct ShapeEntry {
    frf: String,
    re: f64,
    im: f64,
    magnitude: f64,
    phase_deg: f64,
}

#[derive(Serialize)]
struct ModeJson {
    index: usize,
    frequency_hz: f64,
    damping_ratio: f64,
    pole_re: f64,
    pole_im: f64,
    stable_orders: usize,
    lscf_frequency_hz: f64,
    lscf_damping_ratio: f64,
    shape: Vec<ShapeEntry>,
    residues: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct CircleJson {
    index: usize,
    frequency_hz: Option<f64>,
    damping_ratio: Option<f64>,
    mac_with_lsfd: f64,
    frfs_fitted: usize,
}

#[derive(Serialize)]
struct OrderJson {
    order: usize,
    poles: Vec<(f64, f64, PoleStatus)>,
}

#[derive(Serialize)]
struct FitJson {
    frf: String,
    lower_residual: f64,
    upper_residual: f64,
    /// 1 − Σ|H − Ĥ|² / Σ|H|² over the band.
    fit_quality: f64,
}

#[derive(Serialize)]
struct ModalfitJson<'a> {
    input: String,
    quantity: Vec<String>,
    band_hz: (f64, f64),
    max_order: usize,
    weighting: Weighting,
    criteria: CriteriaJson,
    frfs: &'a [String],
    modes: Vec<ModeJson>,
    circle_fit: Vec<CircleJson>,
    mac: Vec<Vec<f64>>,
    fits: Vec<FitJson>,
    refinement: Option<(f64, f64, usize)>,
    #[serde(skip_serializing_if = "Option::is_none")]
    model_modes: Option<Vec<ModelModeJson>>,
    /// Response label → node number in `shapes.uff`.
    uff55_nodes: Vec<(String, i64)>,
    stabilization: Vec<OrderJson>,
}

#[derive(Serialize)]
struct ModelModeJson {
    frequency_hz: f64,
    damping_ratio: f64,
    /// Whether the drive excites it (some residue at the data's responses).
    identifiable: bool,
    /// The identified mode (1-based) of largest MAC within 20 % in frequency.
    matched_mode: Option<usize>,
    mac: Option<f64>,
    frequency_error: Option<f64>,
}

#[derive(Serialize)]
struct CriteriaJson {
    frequency_tol: f64,
    damping_tol: f64,
    mac_min: f64,
    max_damping: f64,
    selection: &'static str,
}

fn ident_err(e: IdentError) -> CliError {
    match e {
        IdentError::Numerical(_) => super::error::computed(e, true),
        other => bad_msg(other),
    }
}

/// Whether the FRFs are per volt or per amp (the drive path's electrical input).
fn per_input(m: &MeasuredFrfs) -> bool {
    m.quantities
        .iter()
        .any(|q| matches!(q.reference, ReferenceKind::Voltage | ReferenceKind::Current))
}

/// Whether the output-error refinement runs: asked (`--refine`), or not refused
/// (`--no-refine`) and the FRFs are not per volt or per amp. On the default's FRFs per volt
/// the LSCF poles agree with the closed form of the voltage-driven assembly to 0.01 % in
/// frequency and 0.3 % in damping, and the refinement moves them away (866.8 Hz ζ 8.5 % to
/// 849.5 Hz ζ 8.6 % on an open-loop run; per amp 1867.6 Hz to 1879.5 Hz), while on FRFs per
/// unit drive acceleration it improves them (tests/modalfit.rs). Per volt the FRFs hold the
/// coil circuit's real poles (4.7, 50 and 1398 Hz: `slipsim model`), which the refinement's
/// model of complex modes and two residuals lacks; that is a likely cause, not an established
/// one (per amp has no coil dynamics and moves too).
fn refines(args: &ModalfitArgs, m: &MeasuredFrfs) -> bool {
    args.refine || (!args.no_refine && !per_input(m))
}

/// Run `slipsim modalfit`.
pub fn run(args: &ModalfitArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    if let Some(p) = &args.out {
        super::common::check_output_dir(p, "--out", args.force)?;
    }
    // 1. Validate.
    let band = args
        .band
        .as_deref()
        .map(|b| super::common::parse_lo_hi("--band", b))
        .transpose()?;
    let options = ReadOptions {
        drive: args.drive.iter().map(|s| s.trim().to_string()).collect(),
    };
    let measured = modalfrf::read(&args.measured, &options)
        .map_err(|e| bad(miette::Report::new(e).wrap_err(args.measured.display().to_string())))?;
    measured.data.validate().map_err(ident_err)?;
    if let Some((lo, hi)) = band {
        let n = measured.data.band_lines(lo, hi).len();
        if n == 0 {
            return Err(bad_msg(format!(
                "--band {lo}:{hi}: no line of the data lies in it (the data run from {} to {} Hz)",
                measured.data.frequency_hz[0],
                measured.data.frequency_hz.last().copied().unwrap_or(0.0)
            )));
        }
    }
    let params = IdentParams {
        band_hz: band,
        max_order: args.order,
        weighting: match args.weighting {
            WeightingArg::InverseMagnitude => Weighting::InverseMagnitude,
            WeightingArg::Uniform => Weighting::Uniform,
        },
        refine: refines(args, &measured).then(RefineParams::default),
        ..IdentParams::default()
    };
    if args.model.is_some() && per_input(&measured) {
        return Err(bad_msg(format!(
            "--model: {} holds FRFs {}; the comparison is with the model's base-driven \
             (fixed-base) modes, which are not the poles of FRFs per volt or per amp (the \
             assembly on its drive path: see `slipsim model` for those modes)",
            args.measured.display(),
            measured.quantities[0].name()
        )));
    }

    let model = match &args.model {
        None => None,
        Some(p) => {
            let path = (p.as_os_str() != "default").then_some(p.as_path());
            let m = super::common::load_assembly(path)?
                .lumped_only("modalfit --model")
                .map_err(|e| bad_msg(e.to_string()))?
                .clone();
            for c in &measured.data.channels {
                if model_node(&m, &c.response).is_none() {
                    return Err(bad_msg(format!(
                        "--model: response `{}` is not a channel or node of the model",
                        c.response
                    )));
                }
            }
            Some(m)
        }
    };

    // 2. Compute.
    let id = identify(&measured.data, &params).map_err(ident_err)?;
    let mut report = build_json(args, &measured, &id, &params);
    if let Some(m) = &model {
        report.model_modes = Some(compare_model(m, &measured.data, &id)?);
    }

    // 3. Write.
    if let Some(dir) = &args.out {
        write_outputs(dir, &measured, &id, &report)?;
    }
    if args.json {
        crate::outln!("{}", to_json(&report)?);
        return Ok(());
    }
    print_table(args, &measured, &id, &report);
    Ok(())
}

fn build_json<'a>(
    args: &ModalfitArgs,
    measured: &MeasuredFrfs,
    id: &'a Identification,
    params: &IdentParams,
) -> ModalfitJson<'a> {
    let data = &measured.data;
    let modes = id
        .modes
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let l = m.lscf_lambda;
            ModeJson {
                index: i + 1,
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                pole_re: m.lambda.re,
                pole_im: m.lambda.im,
                stable_orders: m.stable_orders,
                lscf_frequency_hz: math::norm(l) / (2.0 * PI),
                lscf_damping_ratio: -l.re / math::norm(l),
                shape: id
                    .labels
                    .iter()
                    .zip(&m.shape)
                    .map(|(f, v)| ShapeEntry {
                        frf: f.clone(),
                        re: v.re,
                        im: v.im,
                        magnitude: math::norm(*v),
                        phase_deg: math::arg(*v).to_degrees(),
                    })
                    .collect(),
                residues: m.residues.iter().map(|v| [v.re, v.im]).collect(),
            }
        })
        .collect();
    let circle_fit = id
        .circle
        .iter()
        .zip(&id.modes)
        .enumerate()
        .map(|(i, (c, m))| CircleJson {
            index: i + 1,
            frequency_hz: c.frequency_hz.is_finite().then_some(c.frequency_hz),
            damping_ratio: c.damping_ratio.is_finite().then_some(c.damping_ratio),
            mac_with_lsfd: mac(&c.shape, &m.shape),
            frfs_fitted: c.fits.iter().flatten().count(),
        })
        .collect();
    let shapes: Vec<Vec<c64>> = id.modes.iter().map(|m| m.shape.clone()).collect();
    let (lo, hi) = id.band_hz;
    let range = data.band_lines(lo, hi);
    let fits = data
        .channels
        .iter()
        .enumerate()
        .map(|(o, c)| {
            let (mut num, mut den) = (0.0, 0.0);
            for k in range.clone() {
                let s = id.fit.synthesize(o, data.frequency_hz[k]);
                num += (c.h[k] - s).norm_sqr();
                den += c.h[k].norm_sqr();
            }
            FitJson {
                frf: id.labels[o].clone(),
                lower_residual: id.fit.lower[o],
                upper_residual: id.fit.upper[o],
                fit_quality: 1.0 - num / den.max(1e-300),
            }
        })
        .collect();
    let mut qnames: Vec<String> = measured.quantities.iter().map(|q| q.name()).collect();
    qnames.dedup();
    ModalfitJson {
        input: args.measured.display().to_string(),
        quantity: qnames,
        band_hz: id.band_hz,
        max_order: params.max_order,
        weighting: params.weighting,
        criteria: CriteriaJson {
            frequency_tol: params.criteria.frequency_tol,
            damping_tol: params.criteria.damping_tol,
            mac_min: params.criteria.mac_min,
            max_damping: params.criteria.max_damping,
            selection: "poles with stable frequency and shape, grouped within frequency_tol, \
                        kept when stable at max(3, orders/4) orders",
        },
        frfs: &id.labels,
        modes,
        circle_fit,
        mac: mac_matrix(&shapes, &shapes),
        fits,
        refinement: id
            .refinement
            .map(|r| (r.cost_before, r.cost_after, r.iterations)),
        model_modes: None,
        uff55_nodes: {
            let first = data.channels.first().map(|c| c.reference.clone());
            let labels: Vec<String> = data
                .channels
                .iter()
                .filter(|c| Some(&c.reference) == first.as_ref())
                .map(|c| c.response.clone())
                .collect();
            let nums = slipsim::io::uff55::node_numbers(&labels);
            labels.into_iter().zip(nums).collect()
        },
        stabilization: id
            .stabilization
            .orders
            .iter()
            .map(|o| OrderJson {
                order: o.order,
                poles: o
                    .poles
                    .iter()
                    .map(|p| (p.pole.frequency_hz, p.pole.damping_ratio, p.status))
                    .collect(),
            })
            .collect(),
    }
}

fn model_node(m: &slipsim::model::Model, label: &str) -> Option<usize> {
    m.channels
        .iter()
        .find(|c| c.name == label)
        .map(|c| c.node)
        .or_else(|| m.node_index(label))
}

/// The model's base-driven modes in the band against the identified ones.
fn compare_model(
    m: &slipsim::model::Model,
    data: &FrfData,
    id: &Identification,
) -> Result<Vec<ModelModeJson>, CliError> {
    let dm = slipsim::modal::driven::driven_modes(m).map_err(failed_msg)?;
    let nodes: Vec<usize> = data
        .channels
        .iter()
        .map(|c| model_node(m, &c.response).unwrap_or(0))
        .collect();
    let (lo, hi) = id.band_hz;
    let peak = dm
        .modes
        .iter()
        .map(|md| {
            nodes
                .iter()
                .map(|&n| math::norm(md.residues[n]))
                .fold(0.0, f64::max)
        })
        .fold(0.0_f64, f64::max);
    Ok(dm
        .modes
        .iter()
        .filter(|md| md.frequency_hz >= lo && md.frequency_hz <= hi)
        .map(|md| {
            let shape: Vec<c64> = nodes.iter().map(|&n| md.residues[n]).collect();
            let size = shape.iter().map(|v| math::norm(*v)).fold(0.0, f64::max);
            let best = id
                .modes
                .iter()
                .enumerate()
                .filter(|(_, im)| {
                    (im.frequency_hz - md.frequency_hz).abs() <= 0.2 * md.frequency_hz
                })
                .map(|(i, im)| (i, mac(&im.residues, &shape), im.frequency_hz))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let identifiable = md.excited && size > 1e-9 * peak;
            ModelModeJson {
                frequency_hz: md.frequency_hz,
                damping_ratio: md.damping_ratio,
                identifiable,
                matched_mode: best.filter(|_| identifiable).map(|b| b.0 + 1),
                mac: best.filter(|_| identifiable).map(|b| b.1),
                frequency_error: best
                    .filter(|_| identifiable)
                    .map(|b| (b.2 - md.frequency_hz) / md.frequency_hz),
            }
        })
        .collect())
}

fn sum_frf(data: &FrfData, h: impl Fn(usize, usize) -> c64) -> Vec<f64> {
    let n = data.channels.len().max(1) as f64;
    (0..data.frequency_hz.len())
        .map(|k| {
            (0..data.channels.len())
                .map(|o| math::norm(h(o, k)))
                .sum::<f64>()
                / n
        })
        .collect()
}

/// `modes.csv`: one row per mode: its number (from 1), frequency, damping ratio, and per FRF
/// the shape's re and im (`<label>:re`, `<label>:im`), shortest round trip (`{:?}`).
fn modes_table(id: &Identification) -> Table<'static> {
    let mut t = Table::new();
    t.push(Column::integer(
        "mode",
        "",
        (1..=id.modes.len() as i64).collect::<Vec<_>>(),
    ));
    let each = |f: &dyn Fn(&slipsim::modal::ident::IdentifiedMode) -> f64| {
        id.modes.iter().map(f).collect::<Vec<f64>>()
    };
    t.push(Column::real(
        "frequency",
        "hz",
        each(&|m| m.frequency_hz),
        Number::ShortestGeneral,
    ));
    t.push(Column::real(
        "damping_ratio",
        "",
        each(&|m| m.damping_ratio),
        Number::ShortestGeneral,
    ));
    for (o, l) in id.labels.iter().enumerate() {
        t.push(Column::real(
            format!("{l}:re"),
            "",
            each(&|m| m.shape[o].re),
            Number::ShortestGeneral,
        ));
        t.push(Column::real(
            format!("{l}:im"),
            "",
            each(&|m| m.shape[o].im),
            Number::ShortestGeneral,
        ));
    }
    t
}

/// `mac.csv`: the MAC of every pair of identified shapes, a column per mode (named by its
/// number), six decimals.
fn mac_table(mac: &[Vec<f64>]) -> Table<'_> {
    let mut t = Table::new();
    t.push(Column::integer(
        "mode",
        "",
        (1..=mac.len() as i64).collect::<Vec<_>>(),
    ));
    for j in 0..mac.len() {
        t.push(Column::real(
            (j + 1).to_string(),
            "",
            mac.iter().map(|row| row[j]).collect::<Vec<f64>>(),
            Number::Fixed(6),
        ));
    }
    t
}

fn write_outputs(
    dir: &std::path::Path,
    measured: &MeasuredFrfs,
    id: &Identification,
    report: &ModalfitJson<'_>,
) -> CliResult {
    let data = &measured.data;
    let w = |name: &str, bytes: &[u8]| {
        slipsim::io::write_atomic(&dir.join(name), bytes)
            .map_err(|e| failed_msg(format!("writing {}: {e}", dir.join(name).display())))
    };
    let csv = |t: &Table<'_>| t.encode(TableFormat::Csv).map_err(failed);
    // Everything rendered first, then written.
    let json = to_json(report)?;
    let modes_csv = csv(&modes_table(id))?;
    let mac_csv = csv(&mac_table(&report.mac))?;
    let synth = FrfData {
        frequency_hz: data.frequency_hz.clone(),
        channels: data
            .channels
            .iter()
            .enumerate()
            .map(|(o, c)| slipsim::modal::ident::FrfChannel {
                response: c.response.clone(),
                reference: c.reference.clone(),
                h: data
                    .frequency_hz
                    .iter()
                    .map(|&f| id.fit.synthesize(o, f))
                    .collect(),
            })
            .collect(),
        response: data.response,
    };
    let q: Quantity = measured.quantities[0];
    let synth_csv = csv(&modalfrf::table(&synth, q))?;
    let synth_uff = modalfrf::uff_records(&synth, q)
        .and_then(|r| slipsim::io::uff58::to_bytes(&r, slipsim::io::uff58::Encoding::Ascii))
        .map_err(|e| failed(miette::Report::new(e)))?;
    let first = data.channels.first().map(|c| c.reference.clone());
    let keep: Vec<usize> = (0..data.channels.len())
        .filter(|&o| Some(&data.channels[o].reference) == first.as_ref())
        .collect();
    let nums: Vec<i64> = report.uff55_nodes.iter().map(|n| n.1).collect();
    let shapes: Vec<(c64, Vec<c64>)> = id
        .modes
        .iter()
        .map(|m| (m.lambda, keep.iter().map(|&o| m.shape[o]).collect()))
        .collect();
    let shapes_uff = slipsim::io::uff55::shapes_to_string(
        &format!("slipsim modalfit {}", report.input),
        &nums,
        &shapes,
    );
    std::fs::create_dir_all(dir)
        .map_err(|e| failed_msg(format!("creating {}: {e}", dir.display())))?;
    w("modes.json", json.as_bytes())?;
    w("modes.csv", &modes_csv)?;
    w("mac.csv", &mac_csv)?;
    w("shapes.uff", shapes_uff.as_bytes())?;
    w("synthesized.csv", &synth_csv)?;
    slipsim::io::write_atomic(&dir.join("synthesized.uff"), &synth_uff)
        .map_err(|e| failed_msg(format!("writing synthesized.uff: {e}")))?;
    let sum_m = sum_frf(data, |o, k| data.channels[o].h[k]);
    let sum_s = sum_frf(&synth, |o, k| synth.channels[o].h[k]);
    let selected: Vec<f64> = id.modes.iter().map(|m| m.frequency_hz).collect();
    for ext in ["svg", "png"] {
        stabilization_plot(
            &dir.join(format!("stabilization.{ext}")),
            "Stabilization diagram (LSCF)",
            &id.stabilization,
            &data.frequency_hz,
            &sum_m,
            &selected,
        )
        .map_err(|e| failed_msg(format!("stabilization plot: {e}")))?;
        let (lo, hi) = id.band_hz;
        let spec = PlotSpec {
            title: "Sum FRF: measured vs synthesized from the modes".into(),
            x_label: "Frequency (Hz)".into(),
            y_label: "mean |H|".into(),
            log_y: true,
            x_range: Some((lo, hi)),
            legend: Legend::LowerLeft,
            ..PlotSpec::default()
        };
        let series = vec![
            Series {
                label: "measured".into(),
                x: data.frequency_hz.clone(),
                y: sum_m.clone(),
            },
            Series {
                label: "synthesized".into(),
                x: data.frequency_hz.clone(),
                y: sum_s.clone(),
            },
        ];
        line_plot(&dir.join(format!("synthesis.{ext}")), &spec, &series)
            .map_err(|e| failed_msg(format!("synthesis plot: {e}")))?;
    }
    Ok(())
}

fn print_table(
    args: &ModalfitArgs,
    measured: &MeasuredFrfs,
    id: &Identification,
    report: &ModalfitJson<'_>,
) {
    crate::outln!(
        "{}: {} FRFs ({}), band {:.1}–{:.1} Hz, orders 2–{}",
        args.measured.display(),
        measured.data.channels.len(),
        report.quantity.join(", "),
        id.band_hz.0,
        id.band_hz.1,
        args.order
    );
    if id.refinement.is_none() && !args.no_refine {
        crate::outln!(
            "poles as LSCF found them, not refined: on FRFs per volt or per amp the refinement \
             moves the modes away from the closed form (see the README; --refine to refine)"
        );
    }
    crate::outln!("mode   freq Hz     zeta %  stable  circle-fit Hz  zeta %  MAC(circle,LSFD)");
    for (i, m) in id.modes.iter().enumerate() {
        let c = &report.circle_fit[i];
        crate::outln!(
            "{:>4} {:>9.3} {:>10.4} {:>7} {:>14} {:>7} {:>10.4}",
            i + 1,
            m.frequency_hz,
            100.0 * m.damping_ratio,
            m.stable_orders,
            c.frequency_hz.map_or("-".into(), |f| format!("{f:.3}")),
            c.damping_ratio
                .map_or("-".into(), |z| format!("{:.4}", 100.0 * z)),
            c.mac_with_lsfd
        );
    }
    if let Some(mm) = &report.model_modes {
        crate::outln!("model modes in the band (base-driven, fixed-base poles):");
        crate::outln!("   freq Hz     zeta %  identifiable  matched  MAC      freq error %");
        for m in mm {
            match (m.matched_mode, m.mac, m.frequency_error) {
                (Some(i), Some(c), Some(e)) => crate::outln!(
                    "{:>10.3} {:>10.4}  yes           {:>5}  {:.5}  {:+.4}",
                    m.frequency_hz,
                    100.0 * m.damping_ratio,
                    i,
                    c,
                    100.0 * e
                ),
                _ => crate::outln!(
                    "{:>10.3} {:>10.4}  {}",
                    m.frequency_hz,
                    100.0 * m.damping_ratio,
                    if m.identifiable {
                        "yes (not found)"
                    } else {
                        "no: no participation at the drive"
                    }
                ),
            }
        }
    }
    if let Some(dir) = &args.out {
        crate::outln!("wrote {}", dir.display());
    }
}
