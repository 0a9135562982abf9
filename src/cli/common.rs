//! Arguments and steps shared by the subcommands: reading the test file (or the embedded
//! default) and applying the command-line variants (`--mass`, `--pin-scale`, `--pin-scale-dampers`).

use std::path::{Path, PathBuf};

use super::error::{CliError, bad_msg};
use slipsim::control::{SpecError, TestSpec};
use slipsim::model::assembly::StabilityError;
use slipsim::model::{Assembly, DriveKind, Model};
use slipsim::units::{Dimension, parse_quantity, parse_with_unit};

/// The test file and the model variants every analysis subcommand accepts.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ModelArgs {
    /// Test description (TOML). Without it, the embedded Los Alamos default.
    pub file: Option<PathBuf>,
    /// Attach a test mass between two nodes, e.g. `56lb@5-8` or `25.4kg@5-8`: the mass with its
    /// unit (repeatable; Fig. 5-8). The springs default to k_85 and the dampers to c_85.
    #[arg(long = "mass", value_name = "MASS@N1-N2")]
    pub masses: Vec<String>,
    /// Scale the pin-joint springs, e.g. 0.8 (§6.6 varies the springs only; the dampers stay).
    #[arg(long, value_name = "FACTOR")]
    pub pin_scale: Option<f64>,
    /// Scale the pin-joint dampers, e.g. 0.8 (separately from `--pin-scale`).
    #[arg(long, value_name = "FACTOR")]
    pub pin_scale_dampers: Option<f64>,
}

impl ModelArgs {
    /// Whether a variant (`--mass`, `--pin-scale`, `--pin-scale-dampers`) is given.
    pub fn has_variant(&self) -> bool {
        !self.masses.is_empty() || self.pin_scale.is_some() || self.pin_scale_dampers.is_some()
    }
}

/// Which shaker drives the test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShakerArg {
    /// The physical drive path: the controller's volts through the amplifier into the coil
    /// (the file's `[shaker]`), stopped by the rig's real limits.
    Physical,
    /// The thesis's ideal shaker: the armature follows the drive as a prescribed acceleration.
    Ideal,
}

/// `--shaker` for the commands that drive the assembly (run, simulate, study, advise).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ShakerArgs {
    /// Shaker model: `physical` (volts → amplifier → coil) or `ideal` (prescribed armature
    /// acceleration, thesis §5.4.1). Default: the file's `[shaker] drive` (physical unless it
    /// says `acceleration`).
    #[arg(long, value_enum)]
    pub shaker: Option<ShakerArg>,
}

impl ShakerArgs {
    /// The drive kind for `asm`, refused with the assembly's reason when it does not take it
    /// or the slide-and-bang joint (`slide_bang`, [`Assembly::supports`]).
    pub fn supported_drive(&self, asm: &Assembly, slide_bang: bool) -> Result<DriveKind, CliError> {
        let kind = self.drive(asm.lumped());
        asm.supports(kind, slide_bang)
            .map_err(|e| bad_msg(e.to_string()))?;
        Ok(kind)
    }

    /// The drive kind for `model`.
    pub fn drive(&self, model: &Model) -> DriveKind {
        match self.shaker {
            None => model.shaker.drive,
            Some(ShakerArg::Physical) => DriveKind::Voltage,
            Some(ShakerArg::Ideal) => DriveKind::Acceleration,
        }
    }
}

/// Read a file, or the embedded default when `path` is `None`, once, and show its warnings.
pub fn load_assembly(path: Option<&Path>) -> Result<Assembly, CliError> {
    let asm = Assembly::load(path).map_err(CliError::BadInput)?;
    show_warnings(&asm);
    Ok(asm)
}

/// The text of a test description file and its name for messages; the embedded default when
/// `path` is `None`.
pub fn file_text(path: Option<&Path>) -> Result<(String, String), CliError> {
    Ok(match path {
        None => (
            slipsim::model::DEFAULT_TOML.to_string(),
            slipsim::model::assembly::DEFAULT_NAME.to_string(),
        ),
        Some(p) => (
            std::fs::read_to_string(p)
                .map_err(|e| bad_msg(format!("cannot read {}: {e}", p.display())))?,
            p.display().to_string(),
        ),
    })
}

/// Print the unusual values of the file just read (warnings with the file's line) on stderr.
pub fn show_warnings(asm: &Assembly) {
    for w in asm.warnings() {
        crate::errln!(
            "{:?}",
            miette::Report::new(w.clone()).with_source_code(asm.source().clone())
        );
    }
}

/// The hybrid's table reduction, computed once before the work that uses it, so that its
/// failure has its own exit code (4 when numerical); nothing on the lumped model.
pub fn reduce(asm: &Assembly) -> Result<(), CliError> {
    asm.reduced().map(|_| ()).map_err(|e| {
        let numerical = e.is_numerical();
        super::error::computed(format!("reducing the table: {e}"), numerical)
    })
}

/// Parse `56lb@5-8` into (mass kg, node a, node b).
pub fn parse_mass_spec(spec: &str) -> Result<(f64, String, String), CliError> {
    let (m, pair) = spec.split_once('@').ok_or_else(|| {
        bad_msg(format!(
            "--mass `{spec}`: expected MASS@NODE-NODE, e.g. 56lb@5-8"
        ))
    })?;
    let mass = parse_with_unit(m, Dimension::Mass)
        .map_err(|e| bad_msg(format!("--mass `{spec}`: {e}")))?;
    if mass <= 0.0 {
        return Err(bad_msg(format!(
            "--mass `{spec}`: the mass must be positive"
        )));
    }
    let (a, b) = pair.split_once('-').ok_or_else(|| {
        bad_msg(format!(
            "--mass `{spec}`: expected two nodes joined by `-`, e.g. 5-8"
        ))
    })?;
    Ok((mass, a.trim().to_string(), b.trim().to_string()))
}

impl ModelArgs {
    /// Read the file once (or the embedded default), show its warnings and apply the variants
    /// (`--mass`, `--pin-scale`, `--pin-scale-dampers`); with `--pin-scale`, refuse an
    /// assembly that is no longer stable ([`Assembly::check_stable`]).
    pub fn assembly(&self) -> Result<Assembly, CliError> {
        let mut asm = load_assembly(self.file.as_deref())?;
        self.apply(&mut asm)?;
        Ok(asm)
    }

    /// [`ModelArgs::assembly`] from the file's `text` already read (`name` in messages).
    pub fn assembly_from_text(&self, text: &str, name: &str) -> Result<Assembly, CliError> {
        let mut asm = Assembly::from_text(text, name).map_err(CliError::BadInput)?;
        show_warnings(&asm);
        self.apply(&mut asm)?;
        Ok(asm)
    }

    /// Apply the variants to `asm` ([`apply_variants`]).
    pub fn apply(&self, asm: &mut Assembly) -> Result<(), CliError> {
        apply_variants(asm, &self.masses, self.pin_scale, self.pin_scale_dampers)
    }
}

/// Apply `--mass`, `--pin-scale` (springs) and `--pin-scale-dampers` to an assembly; with
/// `--pin-scale`, check that it stays stable.
pub fn apply_variants(
    asm: &mut Assembly,
    masses: &[String],
    pin_scale: Option<f64>,
    pin_scale_dampers: Option<f64>,
) -> Result<(), CliError> {
    for spec in masses {
        let (mass, a, b) = parse_mass_spec(spec)?;
        let name = asm.lumped().test_mass_name(&a, &b);
        asm.add_test_mass(&name, mass, [&a, &b])
            .map_err(|e| bad_msg(format!("--mass `{spec}`: {e}")))?;
    }
    for (flag, springs, dampers) in [
        ("--pin-scale", pin_scale, None),
        ("--pin-scale-dampers", None, pin_scale_dampers),
    ] {
        if springs.or(dampers).is_none() {
            continue;
        }
        asm.scale_pin_joint(springs, dampers)
            .map_err(|e| bad_msg(format!("{flag}: {e}")))?;
    }
    if let Some(s) = pin_scale {
        asm.check_stable().map_err(|e| match e {
            StabilityError::Unstable { .. } => bad_msg(format!("--pin-scale {s}: {e}")),
            _ => {
                let numerical = e.is_numerical();
                super::error::computed(format!("--pin-scale {s}: {e}"), numerical)
            }
        })?;
    }
    Ok(())
}

/// Serialize to pretty JSON (for `--json` output).
pub fn to_json<T: serde::Serialize>(v: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(v).map_err(|e| super::error::failed_msg(format!("JSON: {e}")))
}

/// The text of `drive_frf.csv` and `drive_frf.uff` (the format `slipsim modalfit` reads,
/// [`slipsim::io::modalfrf::drive_referenced`]) from every channel's H per unit of `reference`
/// (SI) on `frequency_hz`, in the model's channel order.
pub fn drive_frf_files(
    model: &Model,
    reference: slipsim::io::modalfrf::ReferenceKind,
    frequency_hz: &[f64],
    frfs: Vec<(String, Vec<faer::c64>)>,
) -> Result<(String, Vec<u8>), CliError> {
    let driven: Vec<String> = model
        .channels
        .iter()
        .filter(|c| model.driven.contains(&c.node))
        .map(|c| c.name.clone())
        .collect();
    let armature = model
        .driven
        .first()
        .map_or("A", |&i| model.nodes[i].name.as_str());
    let (data, q) =
        slipsim::io::modalfrf::drive_referenced(frequency_hz, frfs, reference, armature, &driven);
    let csv = slipsim::io::modalfrf::to_csv_string(&data, q).map_err(super::error::failed)?;
    let uff = slipsim::io::modalfrf::uff_records(&data, q)
        .and_then(|r| slipsim::io::uff58::to_bytes(&r, slipsim::io::uff58::Encoding::Ascii))
        .map_err(|e| super::error::failed(miette::Report::new(e)))?;
    Ok((csv, uff))
}

/// What the drive of `kind` is as an FRF reference.
pub fn drive_reference(kind: DriveKind) -> slipsim::io::modalfrf::ReferenceKind {
    match kind {
        DriveKind::Voltage => slipsim::io::modalfrf::ReferenceKind::Voltage,
        DriveKind::Acceleration => slipsim::io::modalfrf::ReferenceKind::DriveAcceleration,
    }
}

/// The first of `base`, `base-2`, `base-3`, … that does not exist or is an empty directory:
/// the default output directory of `run`, `simulate` and `study`, so that a second run beside
/// the first does not need `--force` and overwrites nothing. (After 9,999 taken names, `base`
/// itself, which the usual check then refuses.)
pub fn fresh_dir(base: &Path) -> PathBuf {
    let free = |p: &Path| match std::fs::metadata(p) {
        Err(_) => true,
        Ok(m) => {
            m.is_dir()
                && std::fs::read_dir(p)
                    .map(|mut d| d.next().is_none())
                    .unwrap_or(false)
        }
    };
    if free(base) {
        return base.to_path_buf();
    }
    let name = base.as_os_str().to_string_lossy().into_owned();
    (2..10_000)
        .map(|k| PathBuf::from(format!("{name}-{k}")))
        .find(|p| free(p))
        .unwrap_or_else(|| base.to_path_buf())
}

/// Refuse to overwrite an existing non-empty file `path` (given as `flag`) unless `force`;
/// a directory there is always refused. Called before any work starts (issue #22, item 2):
/// exit 2, nothing written.
pub fn check_output_file(path: &Path, flag: &str, force: bool) -> Result<(), CliError> {
    match std::fs::metadata(path) {
        Err(_) => Ok(()),
        Ok(m) if m.is_dir() => Err(bad_msg(format!(
            "{flag} {}: is a directory (expected a file)",
            path.display()
        ))),
        Ok(m) if m.len() > 0 && !force => Err(bad_msg(format!(
            "{flag} {}: exists; pass --force to overwrite it",
            path.display()
        ))),
        Ok(_) => Ok(()),
    }
}

/// Refuse an existing non-empty directory `path` (given as `flag`) unless `force` (which
/// overwrites the files slipsim writes there and leaves the others alone); a file there is
/// always refused. Called before any work starts: exit 2, nothing written.
pub fn check_output_dir(path: &Path, flag: &str, force: bool) -> Result<(), CliError> {
    match std::fs::metadata(path) {
        Err(_) => Ok(()),
        Ok(m) if !m.is_dir() => Err(bad_msg(format!(
            "{flag} {}: is a file (expected a directory)",
            path.display()
        ))),
        Ok(_) => {
            let non_empty = std::fs::read_dir(path)
                .map(|mut d| d.next().is_some())
                .unwrap_or(false);
            if non_empty && !force {
                Err(bad_msg(format!(
                    "{flag} {}: exists and is not empty; pass --force to overwrite its files",
                    path.display()
                )))
            } else {
                Ok(())
            }
        }
    }
}

/// The `--csv FILE`, `--uff FILE` and `--plot DIR` targets of `frf` and `analyze`, checked
/// before any work starts ([`check_output_file`], [`check_output_dir`]).
pub fn check_table_outputs(
    csv: Option<&Path>,
    uff: Option<&Path>,
    plot: Option<&Path>,
    force: bool,
) -> Result<(), CliError> {
    if let Some(p) = csv {
        check_output_file(p, "--csv", force)?;
    }
    if let Some(p) = uff {
        check_output_file(p, "--uff", force)?;
    }
    if let Some(p) = plot {
        check_output_dir(p, "--plot", force)?;
    }
    Ok(())
}

/// The test `run` (and `spec`, `study`) would run on `asm`: its file's `[test]` with the
/// flags ([`TestSpec::of`]).
///
/// # Errors
/// Bad input: the file's `[test]`, `--control` naming no channel, a `--duration` that is not
/// a positive time.
pub fn spec_for(asm: &Assembly, flags: &SpecFlags<'_>) -> Result<TestSpec, CliError> {
    let duration_s = flags
        .duration
        .map(|d| {
            parse_with_unit(d, Dimension::Time).map_err(|e| bad_msg(format!("--duration {d}: {e}")))
        })
        .transpose()?;
    let overrides = slipsim::control::SpecOverrides {
        control: flags.control,
        strategy: flags.strategy.map(Into::into),
        duration_s,
    };
    TestSpec::of(asm, &overrides).map_err(|e| match e {
        SpecError::File(r) => CliError::BadInput(r),
        SpecError::UnknownControl { name, known } => bad_msg(format!(
            "--control {name}: unknown channel (known: {known})"
        )),
        SpecError::Duration(_) => bad_msg(format!(
            "--duration {}: must be positive",
            flags.duration.unwrap_or_default()
        )),
    })
}

/// The flags that shape the test spec.
#[derive(Debug, Clone, Copy, Default)]
pub struct SpecFlags<'a> {
    /// `--control`.
    pub control: &'a [String],
    /// `--strategy`.
    pub strategy: Option<StrategyArg>,
    /// `--duration`.
    pub duration: Option<&'a str>,
}

/// The control set of `frf`: the flags, else the file's `[test]` (channels and
/// strategy), else channel 8 alone.
pub fn control_set(
    asm: &slipsim::model::Assembly,
    control: &[String],
    strategy: Option<StrategyArg>,
) -> Result<ControlSet, CliError> {
    let flags = SpecFlags {
        control,
        strategy,
        duration: None,
    };
    let spec = spec_for(asm, &flags)?;
    Ok(ControlSet {
        label: slipsim::control::reference::label(&spec.control, spec.strategy),
        channels: spec.control,
        strategy: spec.strategy,
    })
}

/// The control channels and how they combine, with their label (`8`, `7+9 averaged`).
#[derive(Debug, Clone)]
pub struct ControlSet {
    /// Channel labels.
    pub channels: Vec<String>,
    /// How they combine.
    pub strategy: slipsim::control::Strategy,
    /// `8`, `7+9 averaged`, `7+9 maximum`.
    pub label: String,
}

/// A frequency range `LO:HI` given as the flag `flag` (`form` shows the expected form in the
/// message): each end a frequency with its unit (`2 kHz`, `10Hz`), or a bare number in Hz, the
/// unit the flags document. Returns (lo, hi), Hz, both finite; their order is the caller's to
/// check.
///
/// # Errors
/// No `:`, an end that is not a finite frequency.
pub fn parse_freq_range(flag: &str, text: &str, form: &str) -> Result<(f64, f64), CliError> {
    let (a, b) = text
        .split_once(':')
        .ok_or_else(|| bad_msg(format!("{flag} `{text}`: expected {form}")))?;
    let end = |s: &str| {
        parse_quantity(s, Dimension::Frequency)
            .map_err(|e| bad_msg(format!("{flag} `{text}`: {e}")))
    };
    Ok((end(a)?, end(b)?))
}

/// A frequency band `LO:HI` of the flag `flag` ([`parse_freq_range`]) with 0 ≤ LO < HI, Hz.
///
/// # Errors
/// As [`parse_freq_range`]; ends out of order or below 0.
pub fn parse_lo_hi(flag: &str, text: &str) -> Result<(f64, f64), CliError> {
    let (lo, hi) = parse_freq_range(flag, text, "LO:HI in Hz, e.g. 10:2000")?;
    if !(lo >= 0.0 && hi > lo) {
        return Err(bad_msg(format!(
            "{flag} `{text}`: the band must run from a lower to a higher frequency, both ≥ 0 (got {lo} and {hi} Hz)"
        )));
    }
    Ok((lo, hi))
}

/// Parse `--band START:STOP` ([`parse_freq_range`]) with the line spacing `df` (Hz) into a
/// validated band.
pub fn parse_band(text: &str, df: f64) -> Result<slipsim::frf::Band, CliError> {
    let (start_hz, stop_hz) = parse_freq_range("--band", text, "START:STOP in Hz, e.g. 10:2000")?;
    let band = slipsim::frf::Band {
        start_hz,
        stop_hz,
        df_hz: df,
    };
    band.validate()
        .map_err(|e| bad_msg(format!("--band/--df: {e}")))?;
    Ok(band)
}

/// Oversampling of `simulate`'s plant: as `run` (`RunOptions::oversample`), the plant runs at
/// 2 × fs and its outputs pass an anti-alias filter before decimation to fs (the work bounds
/// count it).
pub const SIMULATE_OVERSAMPLE: usize = 2;

/// The pin-joint law on the command line (`--joint`, `run` and `simulate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum JointArg {
    /// Linear pin-joint springs.
    Linear,
    /// Slide-and-bang pin joint (§5.4.6, Fig. 5-9).
    SlideBang,
}

impl JointArg {
    /// The library's joint, with the gap `gap_m` for the slide-and-bang joint (`None`: the
    /// thesis's rule).
    pub fn kind(self, gap_m: Option<f64>) -> slipsim::sim::JointKind {
        match self {
            JointArg::Linear => slipsim::sim::JointKind::Linear,
            JointArg::SlideBang => slipsim::sim::JointKind::SlideBang { gap_m },
        }
    }
}

/// A flag's choices mirroring a library enum: the library's types carry no argument-parser
/// derive (the numerics do not depend on clap); each flag enum converts into its library type.
macro_rules! flag_enum {
    ($(#[$m:meta])* $name:ident => $lib:ty { $($(#[$vm:meta])* $v:ident),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
        pub enum $name {
            $($(#[$vm])* $v),*
        }
        impl From<$name> for $lib {
            fn from(x: $name) -> $lib {
                match x {
                    $($name::$v => <$lib>::$v),*
                }
            }
        }
    };
}

flag_enum! {
    /// `--strategy`: how several control channels combine ([`slipsim::control::Strategy`]).
    StrategyArg => slipsim::control::Strategy {
        /// One channel.
        Single,
        /// Line-by-line average of the channels' PSDs.
        Average,
        /// Line-by-line maximum ("extremal control").
        Maximum,
    }
}

flag_enum! {
    /// `--integrator` ([`slipsim::sim::IntegratorKind`]).
    IntegratorArg => slipsim::sim::IntegratorKind {
        /// Exact discretization for first-order-hold input (the default); piecewise exact with
        /// a slide-and-bang joint.
        Exact,
        /// Dormand–Prince 5(4) with PI step control and dense output.
        Dp54,
        /// The thesis's adaptive RK4 with step doubling (`rkqc`, Appendix A).
        Rk4,
    }
}

flag_enum! {
    /// `--drive-synthesis` ([`slipsim::control::Synthesis`]).
    SynthesisArg => slipsim::control::Synthesis {
        /// Continuous, non-periodic stream (√Hann overlap-add of random-phase frames).
        Cola,
        /// The thesis code's scheme: one random-phase frame repeated for the whole loop.
        Thesis,
    }
}

flag_enum! {
    /// `--boundary` ([`slipsim::modal::Boundary`]).
    BoundaryArg => slipsim::modal::Boundary {
        /// Unconstrained (the thesis's Matlab model).
        Free,
        /// Driven nodes held still.
        Fixed,
    }
}

/// Generate the mesh of a validated table (errors are bad input: a point in a cut-out).
pub fn mesh_of(table: &slipsim::model::table::Table) -> Result<slipsim::fe::mesh::Mesh, CliError> {
    slipsim::fe::mesh::Mesh::generate(&table.geometry).map_err(|e| bad_msg(e.to_string()))
}
