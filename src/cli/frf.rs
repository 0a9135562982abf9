//! `slipsim frf`: transfer functions relative to the control channel, notches, CSV, plots.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Serialize;

use super::common::{ControlSet, ModelArgs, control_set, parse_band, to_json};
use super::error::{CliError, CliResult, bad_msg, failed_msg};
use slipsim::frf::{Band, ChannelNotches, Frf, FrfError, Notch, NotchParams, c64};
use slipsim::io::table::{Column, Number, Table, TableFormat};
use slipsim::math;
use slipsim::model::{Assembly, load_path_order};
use slipsim::report::frf_plot::{channels_plot, variants_plot};
use slipsim::units::LB;

/// Arguments of `slipsim frf`.
#[derive(Debug, Clone, clap::Args)]
pub struct FrfArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    /// Control channel(s), e.g. `8` or `7,9` (default: the file's `[test]` control, else 8).
    /// With several, the transfer functions are relative to the signal the controller
    /// equalizes: the channels' PSDs averaged (or their maximum, `--strategy maximum`).
    #[arg(long, value_delimiter = ',')]
    pub control: Vec<String>,
    /// How several control channels combine (default: the file's, else average for several).
    #[arg(long, value_enum)]
    pub strategy: Option<super::common::StrategyArg>,
    /// Frequency band, Hz, as START:STOP.
    #[arg(long, default_value = "10:2000", allow_hyphen_values = true)]
    pub band: String,
    /// Line spacing, Hz.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub df: f64,
    /// JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the transfer functions as CSV (frequency_hz, then `<ch>` and `<ch>_phase_deg`).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the transfer functions as UFF dataset 58 (ASCII, one FRF record per channel,
    /// response = the channel, reference = --control, g/g; with `--input voltage|current`:
    /// acceleration per volt or per amp in SI, reference `drive` or `current`, the records
    /// `slipsim modalfit` reads).
    #[arg(long, value_name = "FILE")]
    pub uff: Option<PathBuf>,
    /// Write log-log plots (SVG and PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// Compute even a band beyond the ceilings (above 100 kHz, or more than 10⁶ lines; see the
    /// README's "Bounds"). Without it such a band is refused (exit 2) before any work starts.
    #[arg(long)]
    pub allow_large: bool,
    /// Channels overlaid in `frf_channels` (comma separated, e.g. `A,G,C,E,2,5,8` for the
    /// thesis's load path of Figs 6-3, 6-12). Default: every channel (small multiples past 8).
    #[arg(long, value_delimiter = ',')]
    pub plot_channels: Vec<String>,
    /// What the transfer functions are referenced to: `acceleration` (every channel relative to
    /// the control channel, the thesis's view; the default), `voltage` (per volt of controller
    /// drive through the file's amplifier in voltage mode: every channel in g/V, the coil current
    /// in A/V, the electrical impedance u/i in Ω, the coil force in lbf/V) or `current` (per amp
    /// of coil current, as a current-mode amplifier imposes it: g/A, impedance, lbf/A).
    #[arg(long, value_enum, default_value = "acceleration")]
    pub input: InputArg,
}

/// The reference of `frf`'s transfer functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputArg {
    /// Relative to the control channel's acceleration.
    Acceleration,
    /// Per volt of controller drive (voltage-mode amplifier).
    Voltage,
    /// Per amp of coil current.
    Current,
}

fn frf_err(e: FrfError) -> CliError {
    match e {
        FrfError::UnknownChannel { .. } | FrfError::BadBand { .. } => bad_msg(e),
        other => {
            let numerical = other.is_numerical();
            super::error::computed(other, numerical)
        }
    }
}

#[derive(Serialize)]
struct MagPhase {
    magnitude: Vec<f64>,
    phase_deg: Vec<f64>,
}

impl MagPhase {
    fn of(h: &[slipsim::frf::c64]) -> MagPhase {
        MagPhase {
            magnitude: h.iter().map(|v| math::norm(*v)).collect(),
            phase_deg: h
                .iter()
                .map(|v| slipsim::frf::transfer::phase_deg(*v))
                .collect(),
        }
    }
}

#[derive(Serialize)]
struct FrfJson<'a> {
    control: &'a str,
    model: &'a str,
    method: &'static str,
    /// The FE table's reduction (an assembly with a table).
    #[serde(skip_serializing_if = "Option::is_none")]
    reduction: Option<slipsim::model::assembly::ReductionSummary>,
    frequency_hz: &'a [f64],
    channels: BTreeMap<&'a str, MagPhase>,
    notches: BTreeMap<&'a str, &'a [Notch]>,
    first_notch: BTreeMap<&'a str, Option<Notch>>,
    /// Ẍ_A / Ẍ_c.
    drive_demand: MagPhase,
    /// Shaker force per unit control acceleration, lbf/g.
    shaker_force_lbf_per_g: MagPhase,
}

struct Computed {
    frf: Frf,
    notches: Vec<ChannelNotches>,
    method: &'static str,
}

/// The transfer functions of `asm` relative to `control` and their notches
/// ([`slipsim::control::reference::assembly_transfer`]).
fn compute(asm: &Assembly, control: &ControlSet, lines: &[f64]) -> Result<Computed, CliError> {
    let t = slipsim::control::reference::assembly_transfer(
        asm,
        &control.channels,
        control.strategy,
        lines,
        &NotchParams::default(),
    )
    .map_err(frf_err)?;
    Ok(Computed {
        frf: t.frf,
        notches: t.notches,
        method: t.method,
    })
}

/// Push the columns `<name>_<unit>` (|h|, shortest round trip in exponent form) and
/// `<name>_phase_deg` (six decimals).
fn push_mag_phase(t: &mut Table<'_>, name: &str, unit: &str, h: &[c64]) {
    t.push(Column::real(
        name,
        unit,
        h.iter().map(|&v| math::norm(v)).collect::<Vec<f64>>(),
        Number::ShortestExp,
    ));
    t.push(Column::real(
        format!("{name}_phase"),
        "deg",
        h.iter()
            .map(|&v| slipsim::frf::transfer::phase_deg(v))
            .collect::<Vec<f64>>(),
        Number::Fixed(6),
    ));
}

/// The channels `--plot` overlays: `--plot-channels`, else every channel (load-path order:
/// the lumped labels the thesis uses first where the file has them, then file order).
fn plot_channels_of(args: &FrfArgs, asm: &Assembly) -> Vec<String> {
    if args.plot_channels.is_empty() {
        load_path_order(&asm.channel_names())
    } else {
        args.plot_channels.clone()
    }
}

/// The project's CSV transfer-function layout: `frequency_hz`, then per channel `<ch>` (|H|) and
/// `<ch>_phase_deg`, channels in load-path order.
pub fn frf_table(frf: &Frf) -> Table<'_> {
    let mut t = Table::new();
    t.push(Column::real(
        "frequency",
        "hz",
        &frf.frequency_hz[..],
        Number::Shortest,
    ));
    for name in load_path_order(&frf.channel_names()) {
        if let Some(c) = frf.channel(&name) {
            push_mag_phase(&mut t, &name, "", &c.h);
        }
    }
    t
}

/// Run `slipsim frf`.
pub fn run(args: &FrfArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    super::common::check_table_outputs(
        args.csv.as_deref(),
        args.uff.as_deref(),
        args.plot.as_deref(),
        args.force,
    )?;
    let base = super::common::load_assembly(args.model.file.as_deref())?;
    let mut asm = base.clone();
    args.model.apply(&mut asm)?;
    // 1. Validate everything.
    let band = parse_band(&args.band, args.df)?;
    let names = asm.channel_names();
    super::bounds::check_frf(&band, &args.band, names.len(), args.allow_large)?;
    for ch in &args.plot_channels {
        if !names.contains(ch) {
            return Err(bad_msg(format!(
                "--plot-channels: unknown channel `{ch}` (known: {})",
                names.join(", ")
            )));
        }
    }
    let lines = band.lines().map_err(frf_err)?;
    if args.input != InputArg::Acceleration {
        if let Some(path) = &args.uff {
            slipsim::io::frfuff::check_labels(names.iter().map(String::as_str))
                .map_err(|e| bad_msg(format!("--uff {}: {e}", path.display())))?;
        }
        return run_driven(args, &asm, &lines);
    }
    let control = control_set(&asm, &args.control, args.strategy)?;
    if let Some(path) = &args.uff {
        slipsim::io::frfuff::check_labels(names.iter().map(String::as_str))
            .map_err(|e| bad_msg(format!("--uff {}: {e}", path.display())))?;
    }
    super::common::reduce(&asm)?;
    let has_variant = args.model.has_variant();

    // 2. Compute.
    let c = compute(&asm, &control, &lines)?;
    let baseline = if has_variant && args.plot.is_some() {
        Some(compute(&base, &control, &lines)?)
    } else {
        None
    };
    let variant_label = variant_label(&args.model);

    // 3. Write.
    if let Some(path) = &args.csv {
        frf_table(&c.frf)
            .write(path, TableFormat::Csv)
            .map_err(super::error::failed)?;
    }
    if let Some(path) = &args.uff {
        slipsim::io::frfuff::write_frf(path, &c.frf)
            .map_err(|e| failed_msg(format!("writing {}: {e}", path.display())))?;
    }
    if let Some(dir) = &args.plot {
        let plot_channels = plot_channels_of(args, &asm);
        let chans: Vec<&str> = plot_channels.iter().map(String::as_str).collect();
        let title = format!(
            "Transfer functions re control {}{}",
            control.label,
            if has_variant {
                format!(" ({variant_label})")
            } else {
                String::new()
            }
        );
        channels_plot(&c.frf, &chans, &title)
            .write_both(dir, "frf_channels")
            .map_err(failed_msg)?;
        if let Some(b) = &baseline {
            for ch in ["2", "5"] {
                if asm.channel_index(ch).is_none() {
                    continue;
                }
                let v = [("baseline", &b.frf), (variant_label.as_str(), &c.frf)];
                variants_plot(
                    &v,
                    ch,
                    &format!(
                        "Channel {ch} re control {}: baseline vs variant",
                        control.label
                    ),
                )
                .write_both(dir, &format!("frf_variant_{ch}"))
                .map_err(failed_msg)?;
            }
        }
    }
    if args.json {
        let out = FrfJson {
            control: &control.label,
            model: asm.title(),
            method: c.method,
            reduction: asm.reduction_summary().ok().flatten(),
            frequency_hz: &c.frf.frequency_hz,
            channels: c
                .frf
                .channels()
                .map(|(name, ch)| (name, MagPhase::of(&ch.h)))
                .collect(),
            notches: c
                .notches
                .iter()
                .map(|n| (n.channel.as_str(), n.notches.as_slice()))
                .collect(),
            first_notch: c
                .notches
                .iter()
                .map(|n| (n.channel.as_str(), n.first().copied()))
                .collect(),
            drive_demand: MagPhase::of(&c.frf.drive_demand),
            shaker_force_lbf_per_g: MagPhase::of(
                &c.frf
                    .shaker_force
                    .iter()
                    .map(|f| f / LB)
                    .collect::<Vec<_>>(),
            ),
        };
        crate::outln!("{}", to_json(&out)?);
        return Ok(());
    }
    print_table(&asm, &control, &band, &c, &variant_label, has_variant);
    Ok(())
}

fn variant_label(m: &ModelArgs) -> String {
    let mut parts: Vec<String> = m.masses.iter().map(|s| format!("mass {s}")).collect();
    if let Some(s) = m.pin_scale {
        parts.push(format!("pin-joint springs x{s}"));
    }
    if let Some(s) = m.pin_scale_dampers {
        parts.push(format!("pin-joint dampers x{s}"));
    }
    if parts.is_empty() {
        "nominal".into()
    } else {
        parts.join(", ")
    }
}

fn print_table(
    asm: &Assembly,
    control: &ControlSet,
    band: &Band,
    c: &Computed,
    variant: &str,
    has_variant: bool,
) {
    crate::outln!("{}", asm.title());
    if let Ok(Some(r)) = asm.reduction_summary() {
        crate::outln!(
            "hybrid FE model: {} table DOF reduced to {} ({} modes to {:.0} Hz, highest {:.0} Hz, + {} residual vectors); x mass {:.1} kg",
            r.table_dof,
            r.coordinates,
            r.kept_modes,
            r.keep_hz,
            r.highest_kept_hz,
            r.residual_vectors,
            r.x_mass_kg
        );
    }
    crate::outln!(
        "transfer functions re control {}, {}–{} Hz at {} Hz ({} lines, {} method){}",
        control.label,
        band.start_hz,
        band.stop_hz,
        band.df_hz,
        c.frf.frequency_hz.len(),
        c.method,
        if has_variant {
            format!("; variant: {variant}")
        } else {
            String::new()
        }
    );
    crate::outln!("notch depth: below the smaller of the two neighbouring maxima\n");
    crate::outln!(
        "{:>7} {:>15} {:>10} {:>8} {:>9}",
        "channel",
        "1st notch Hz",
        "depth dB",
        "notches",
        "max |H|"
    );
    for name in load_path_order(&c.frf.channel_names()) {
        let ch = c.frf.channel(&name).expect("from the list");
        let n = c
            .notches
            .iter()
            .find(|n| n.channel == name)
            .expect("one entry per channel");
        let hmax = ch.h.iter().map(|v| math::norm(*v)).fold(0.0_f64, f64::max);
        if control.channels.len() == 1 && ch.node == c.frf.control_node {
            crate::outln!(
                "{:>7} {:>15} {:>10} {:>8} {:>9.3}",
                name,
                "(control)",
                "",
                "",
                hmax
            );
            continue;
        }
        match n.first() {
            Some(f) => crate::outln!(
                "{:>7} {:>15.1} {:>10.1} {:>8} {:>9.3}",
                name,
                f.frequency_hz,
                f.depth_db,
                n.notches.len(),
                hmax
            ),
            None => crate::outln!(
                "{:>7} {:>15} {:>10} {:>8} {:>9.3}",
                name,
                "none",
                "",
                0,
                hmax
            ),
        }
    }
}

/// The drive-referenced transfer functions of `frf --input voltage|current`, per line.
#[derive(Serialize)]
struct DrivenJson<'a> {
    model: &'a str,
    /// `V` or `A`: what one unit of input is.
    per: &'static str,
    /// The amplifier and its gain (voltage input).
    amplifier: String,
    frequency_hz: &'a [f64],
    /// Every channel's acceleration per unit input, g/V or g/A.
    channels: BTreeMap<String, MagPhase>,
    /// Coil current per unit input, A/V (1 for current input).
    current: MagPhase,
    /// Electrical impedance u/i at the coil, Ω.
    impedance_ohm: MagPhase,
    /// Coil force Bl·i per unit input, lbf/V or lbf/A.
    force_lbf: MagPhase,
}

/// `frf --input voltage|current` on any assembly: every channel's acceleration per volt of
/// controller drive (the file's amplifier in voltage mode) or per amp of coil current (a
/// current-mode amplifier of 1 A/V), the coil current, the electrical impedance and the coil
/// force, by a direct solve of the assembly's drive-path system per line.
fn run_driven(args: &FrfArgs, asm: &Assembly, lines: &[f64]) -> CliResult {
    use slipsim::frf::c64;
    use slipsim::model::shaker::AmplifierMode;
    let mut asm = asm.clone();
    let amp = &mut asm.lumped_mut().shaker.amplifier;
    let per = match args.input {
        InputArg::Current => {
            // A current-mode amplifier of 1 A/V: the response per amp of coil current.
            amp.mode = AmplifierMode::Current;
            amp.gain = 1.0;
            "A"
        }
        _ => {
            amp.mode = AmplifierMode::Voltage;
            "V"
        }
    };
    let (sys, observables) = asm
        .channel_system(slipsim::model::DriveKind::Voltage)
        .map_err(|e| {
            let numerical = e.is_numerical();
            super::error::computed(format!("reducing the table: {e}"), numerical)
        })?;
    let plan = slipsim::frf::hybrid::HybridFrf::for_channels(sys, observables);
    let m = asm.lumped();
    let sh = &m.shaker;
    let names = load_path_order(&asm.channel_names());
    let mut chans: BTreeMap<String, Vec<c64>> = BTreeMap::new();
    let (mut cur, mut imp, mut force) = (Vec::new(), Vec::new(), Vec::new());
    for &f in lines {
        let x = plan.plan.response(f).map_err(frf_err)?;
        for (name, o) in &plan.channels {
            chans
                .entry(name.clone())
                .or_default()
                .push(slipsim::frf::system::observable_at(o, &x, f) * (1.0 / slipsim::units::G));
        }
        let fc = plan.plan.force(&x, f);
        let i = sh.coil_current(fc);
        let v = plan.plan.observable(
            &plan.plan.sys.observables[slipsim::model::system::OBS_VELOCITY],
            &x,
            f,
        );
        // u = R i + iωL i + Bl v̄ at the coil (= G·1 in voltage mode).
        let u = sh.coil_voltage(i, v, f);
        cur.push(i);
        imp.push(u / i);
        force.push(fc * (1.0 / slipsim::units::LBF));
    }
    let unit = format!("g/{per}");
    if let Some(path) = &args.csv {
        let mut t = Table::new();
        t.push(Column::real("frequency", "hz", lines, Number::Shortest));
        for n in &names {
            push_mag_phase(&mut t, n, &unit, &chans[n]);
        }
        push_mag_phase(&mut t, "current", &format!("a_per_{per}"), &cur);
        push_mag_phase(&mut t, "impedance", "ohm", &imp);
        push_mag_phase(&mut t, "force", &format!("lbf_per_{per}"), &force);
        t.write(path, TableFormat::Csv)
            .map_err(super::error::failed)?;
    }
    if let Some(path) = &args.uff {
        // Per volt (or per amp) in SI, the records `slipsim modalfit` reads.
        let reference = match per {
            "A" => slipsim::io::modalfrf::ReferenceKind::Current,
            _ => slipsim::io::modalfrf::ReferenceKind::Voltage,
        };
        let frfs = asm
            .channel_names()
            .into_iter()
            .map(|c| {
                let h = chans[&c].iter().map(|h| h * slipsim::units::G).collect();
                (c, h)
            })
            .collect();
        let (_, uff) = super::common::drive_frf_files(m, reference, lines, frfs)?;
        slipsim::io::write_atomic(path, &uff)
            .map_err(|e| failed_msg(format!("writing {}: {e}", path.display())))?;
    }
    if let Some(dir) = &args.plot {
        use slipsim::report::plot::{PlotSpec, Series, small_multiples, stacked_plot};
        // More than 8 channels go into small multiples (one image, panels of at most 8).
        let plot = |stem: &str, spec: &PlotSpec, series: &[Series]| -> CliResult {
            let panels = small_multiples(spec, series.to_vec());
            for ext in ["svg", "png"] {
                stacked_plot(&dir.join(format!("{stem}.{ext}")), &panels)
                    .map_err(|e| failed_msg(e.to_string()))?;
            }
            Ok(())
        };
        let series: Vec<Series> = plot_channels_of(args, &asm)
            .iter()
            .map(|c| Series {
                label: format!("channel {c}"),
                x: lines.to_vec(),
                y: chans[c].iter().map(|h| math::norm(*h)).collect(),
            })
            .collect();
        plot(
            "frf_channels",
            &PlotSpec {
                title: format!("Acceleration per {per} of drive"),
                x_label: "Frequency (Hz)".into(),
                y_label: format!("|H| ({unit})"),
                log_x: true,
                log_y: true,
                ..PlotSpec::default()
            },
            &series,
        )?;
        plot(
            "impedance",
            &PlotSpec {
                title: "Electrical impedance at the coil, u/i".into(),
                x_label: "Frequency (Hz)".into(),
                y_label: "|Z| (Ω)".into(),
                log_x: true,
                log_y: true,
                ..PlotSpec::default()
            },
            &[Series {
                label: "electrical impedance |u/i| (Ω)".into(),
                x: lines.to_vec(),
                y: imp.iter().map(|h| math::norm(*h)).collect(),
            }],
        )?;
    }
    let mp = |v: &[c64]| MagPhase::of(v);
    let amplifier = match args.input {
        InputArg::Current => "per amp of coil current".to_string(),
        _ => format!(
            "{} in voltage mode, gain {:.3} V/V",
            sh.amplifier.name, sh.amplifier.gain
        ),
    };
    if args.json {
        let out = DrivenJson {
            model: asm.title(),
            per,
            amplifier,
            frequency_hz: lines,
            channels: chans.iter().map(|(k, v)| (k.clone(), mp(v))).collect(),
            current: mp(&cur),
            impedance_ohm: mp(&imp),
            force_lbf: mp(&force),
        };
        crate::outln!("{}", to_json(&out)?);
        return Ok(());
    }
    crate::outln!(
        "{} — transfer functions per {per} of drive ({amplifier}), {:.0}–{:.0} Hz",
        asm.title(),
        lines[0],
        lines[lines.len() - 1]
    );
    let at = |f: f64| {
        lines
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - f).abs().total_cmp(&(b.1 - f).abs()))
            .map_or(0, |(k, _)| k)
    };
    let probes: Vec<usize> = [20.0, 100.0, 300.0, 835.0, 1500.0, 2000.0]
        .iter()
        .map(|&f| at(f))
        .collect();
    crate::out!("{:<22}", "quantity");
    for &k in &probes {
        crate::out!(" {:>11}", format!("{:.0} Hz", lines[k]));
    }
    crate::outln!();
    let row = |name: &str, v: &[c64]| {
        crate::out!("{name:<22}");
        for &k in &probes {
            crate::out!(" {:>11.4e}", math::norm(v[k]));
        }
        crate::outln!();
    };
    for n in &names {
        row(&format!("{n} ({unit})"), &chans[n]);
    }
    row(&format!("current (A/{per})"), &cur);
    row("impedance u/i (Ω)", &imp);
    row(&format!("coil force (lbf/{per})"), &force);
    Ok(())
}
