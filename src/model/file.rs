//! Stage 1 of reading a test description: serde structs that mirror the TOML file and keep the
//! byte span of every value, so stage 2 ([`super::build`]) can point at the offending item.
//! These structs only check form (field names, types); meaning is checked in stage 2.

use serde::Deserialize;
use serde_spanned::Spanned;

/// A quantity as written: a string with a unit (`"56 lb"`), or a bare number, which stage 2
/// accepts only for a pure number (Poisson's ratio, the crest factor; see
/// [`crate::units::Dimension::needs_unit`]) and otherwise refuses with the unit it expects.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Quantity {
    /// A bare number (a pure number; any other quantity is refused without its unit).
    Number(f64),
    /// A number with a unit, e.g. `"56 lb"`.
    Text(String),
}

/// A quantity with the span it came from.
pub type SQ = Spanned<Quantity>;
/// A name with the span it came from.
pub type SName = Spanned<String>;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileDoc {
    /// A title for reports.
    pub title: Option<String>,
    /// Lumped masses.
    #[serde(default, rename = "node")]
    pub nodes: Vec<NodeDoc>,
    /// Springs and dampers between node pairs.
    #[serde(default, rename = "connection")]
    pub connections: Vec<ConnectionDoc>,
    /// Plate elements contributing x-direction stiffness and mass.
    #[serde(default, rename = "plate")]
    pub plates: Vec<PlateDoc>,
    /// The nodes the shaker drives.
    pub driven: Option<DrivenDoc>,
    /// Accelerometer channels.
    #[serde(default, rename = "channel")]
    pub channels: Vec<ChannelDoc>,
    /// Test masses (specimens) between two nodes.
    #[serde(default, rename = "test_mass")]
    pub test_masses: Vec<TestMassDoc>,
    /// The pin-joint connections, a named group.
    pub pin_joint: Option<PinJointDoc>,
    /// Defaults for items that leave values out.
    pub defaults: Option<DefaultsDoc>,
    /// Shaker ratings.
    pub shaker: Option<ShakerDoc>,
    /// The random test run on the assembly (validated by the control module).
    pub test: Option<TestDoc>,
    /// The continuous slip table from its geometry (issue #21), for `mesh` and the FE `modes`.
    pub table: Option<TableDoc>,
}

/// `[table]`: the slip table as a layered plate, meshed by slipsim (see [`crate::fe`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableDoc {
    /// Length along x, the excitation.
    pub length: SQ,
    /// Width along y.
    pub width: SQ,
    /// Element size.
    pub mesh: SQ,
    /// The layer stack, bottom first.
    pub layers: Spanned<Vec<TableLayerDoc>>,
    /// Named points by (x, y).
    #[serde(default)]
    pub points: Vec<TablePointDoc>,
    /// Rectangular cut-outs.
    #[serde(default)]
    pub cutouts: Vec<CutoutDoc>,
    /// Added local masses.
    #[serde(default)]
    pub masses: Vec<TableMassDoc>,
    /// `"consistent"` (default) or `"lumped"` mass matrix.
    pub mass_matrix: Option<SName>,
    /// The oil film under the table (optional; without it and bearings the plate is free).
    pub oil_film: Option<OilFilmDoc>,
    /// Hydrostatic bearings.
    #[serde(default)]
    pub bearings: Vec<BearingDoc>,
    /// Links from lumped nodes (the driver bar) to a line of the table: the hybrid model.
    #[serde(default, rename = "link")]
    pub links: Vec<LinkDoc>,
}

/// `[[table.link]]`: a spring (and damper) in x from a lumped node to the table nodes on the
/// line x = `x`, `y[0]` ≤ y ≤ `y[1]`, at height `z` above the table's underside.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkDoc {
    /// The lumped node.
    pub node: SName,
    /// x of the line.
    pub x: SQ,
    /// [from, to] along y.
    pub y: Spanned<Vec<SQ>>,
    /// Height of the attachment above the underside (default: the neutral plane).
    pub z: Option<SQ>,
    /// Total stiffness of the link, spread over the line.
    pub k: SQ,
    /// Total damping (default 0).
    pub c: Option<SQ>,
}

/// `[table.oil_film]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OilFilmDoc {
    /// Normal stiffness per unit area (required).
    pub stiffness: SQ,
    /// Normal damping per unit area (default 0).
    pub damping: Option<SQ>,
    /// Dynamic viscosity (default ISO VG 32 at 40 °C).
    pub viscosity: Option<SQ>,
    /// Film thickness (required).
    pub thickness: SQ,
}

/// A hydrostatic bearing: `{ name, x, y, ky, kz, cy, cz }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BearingDoc {
    /// Label.
    pub name: SName,
    /// x.
    pub x: SQ,
    /// y.
    pub y: SQ,
    /// Stiffness in y.
    pub ky: SQ,
    /// Stiffness in z.
    pub kz: SQ,
    /// Damping in y (default 0).
    pub cy: Option<SQ>,
    /// Damping in z (default 0).
    pub cz: Option<SQ>,
}

/// One layer of the table: `{ thickness, E, nu, density }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableLayerDoc {
    /// Thickness.
    pub thickness: SQ,
    /// Young's modulus.
    #[serde(rename = "E")]
    pub youngs: SQ,
    /// Poisson's ratio.
    pub nu: SQ,
    /// Density.
    pub density: SQ,
}

/// A named point of the table: `{ name, x, y }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablePointDoc {
    /// Label, e.g. `"8"`.
    pub name: SName,
    /// x.
    pub x: SQ,
    /// y.
    pub y: SQ,
}

/// A rectangular cut-out: `{ x = [x0, x1], y = [y0, y1] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CutoutDoc {
    /// x range.
    pub x: Spanned<Vec<SQ>>,
    /// y range.
    pub y: Spanned<Vec<SQ>>,
}

/// An added local mass: `{ name, x, y, mass }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableMassDoc {
    /// Label.
    pub name: SName,
    /// x.
    pub x: SQ,
    /// y.
    pub y: SQ,
    /// Mass.
    pub mass: SQ,
}

/// A quantity or a list of quantities (per breakpoint), with the span of the whole value.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum QuantityOrList {
    /// One value for every breakpoint.
    One(Quantity),
    /// One value per breakpoint.
    Many(Vec<Quantity>),
}

/// `alarm = "3 dB"` or `alarm = ["3 dB", "4 dB", …]`.
pub type OneOrMany = Spanned<QuantityOrList>;

/// `[test]`: the random vibration test (thesis Table 4.4). Every field is optional; the defaults
/// are Table 4.4's.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TestDoc {
    /// Reference PSD breakpoints `[[f, psd], ...]`.
    pub reference: Option<Spanned<Vec<Spanned<Vec<SQ>>>>>,
    /// Slope below the first breakpoint (dB/oct).
    pub initial_slope: Option<SQ>,
    /// Slope above the last breakpoint (dB/oct).
    pub final_slope: Option<SQ>,
    /// Analysis bandwidth (Hz).
    pub bandwidth: Option<SQ>,
    /// Number of spectral lines.
    pub lines: Option<Spanned<i64>>,
    /// Frames averaged per loop.
    pub frames_per_loop: Option<Spanned<i64>>,
    /// Discount exponent θ (P = 2^θ).
    pub discount_exponent: Option<Spanned<i64>>,
    /// Alarm band ±dB (one, or one per breakpoint).
    pub alarm: Option<OneOrMany>,
    /// Abort band ±dB.
    pub abort: Option<OneOrMany>,
    /// Lines outside the alarm band that trigger an alarm.
    pub alarm_lines: Option<Spanned<i64>>,
    /// Lines outside the abort band that trigger an abort.
    pub abort_lines: Option<Spanned<i64>>,
    /// Grms alarm level.
    pub grms_alarm: Option<SQ>,
    /// Grms abort level.
    pub grms_abort: Option<SQ>,
    /// Start level (dB re full level).
    pub start_level: Option<SQ>,
    /// Level increment (dB).
    pub level_step: Option<SQ>,
    /// Test time at full level.
    pub duration: Option<SQ>,
    /// Control channel(s).
    pub control: Option<Spanned<Vec<SName>>>,
    /// `single`, `average` or `maximum`.
    pub strategy: Option<SName>,
    /// Fast initial equalization (low-level pre-test).
    pub fast_initial_eq: Option<bool>,
    /// Step the level after this many loops even if not in tolerance (0 = only when in tolerance).
    pub max_loops_per_level: Option<Spanned<i64>>,
    /// Loops at full level over which the transfer functions are measured.
    pub measure_loops: Option<Spanned<i64>>,
    /// Butterworth band-pass drive filter.
    pub drive_filter: Option<DriveFilterDoc>,
    /// Shaker and drive limits.
    pub limits: Option<LimitsDoc>,
}

/// `[test.drive_filter]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveFilterDoc {
    /// Butterworth order (of the low-pass prototype).
    pub order: Option<Spanned<i64>>,
    /// Lower corner.
    pub low: Option<SQ>,
    /// Upper corner.
    pub high: Option<SQ>,
    /// Set false to send the drive unfiltered.
    pub enabled: Option<bool>,
}

/// `[test.limits]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsDoc {
    /// Drive (armature acceleration) rms limit.
    pub drive_rms: Option<SQ>,
    /// Drive peak limit.
    pub drive_peak: Option<SQ>,
    /// Amplifier: `TA130` (8,000 lbf rms / 11,000 lbf peak) or `TA360` (15,500 / 16,000),
    /// replacing the shaker's amplifier for this test.
    pub amplifier: Option<SName>,
    /// Largest controller output, V peak (compared with k·σ of the drive).
    pub controller_output_peak: Option<SQ>,
    /// k of the k·σ compared with the peak ratings (3).
    pub crest_factor: Option<SQ>,
    /// Clip the drive at k·σ (Table 4.4's "Drive Clipping? N": off).
    pub drive_clipping: Option<bool>,
}

/// `[[node]]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeDoc {
    /// Label, e.g. `"8"` or `"A"`.
    pub name: SName,
    /// Lumped mass (plates add to it).
    pub mass: SQ,
    /// Free text.
    pub description: Option<String>,
}

/// `connection = [{ nodes = ["4", "1"], k = …, c = … }]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConnectionDoc {
    /// The two nodes.
    pub nodes: Spanned<Vec<SName>>,
    /// Spring value in the thesis's sign convention (K_ii += k, K_ij −= k).
    #[serde(default)]
    pub k: Option<SQ>,
    /// Damper value, same convention.
    #[serde(default)]
    pub c: Option<SQ>,
}

/// `[[plate]]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateDoc {
    /// Label.
    pub name: SName,
    /// `"rectangle"` or `"triangle"`.
    pub shape: SName,
    /// Corner nodes, in the order of `corners`.
    pub nodes: Spanned<Vec<SName>>,
    /// Corner coordinates (x, y), lengths.
    pub corners: Spanned<Vec<Vec<SQ>>>,
    /// A single material: thickness…
    pub thickness: Option<SQ>,
    /// …Young's modulus…
    #[serde(rename = "E")]
    pub youngs: Option<SQ>,
    /// …and Poisson's ratio.
    pub nu: Option<SQ>,
    /// Or a layered stack (Eq. 5.4).
    pub layers: Option<Spanned<Vec<LayerDoc>>>,
    /// Mass of the element, split equally to its corners.
    pub mass: Option<SQ>,
    /// Which in-plane axis of the element is the excitation direction: `"x"` (default) or `"y"`.
    pub excitation: Option<SName>,
}

/// One layer of a stack.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerDoc {
    /// Thickness.
    pub thickness: SQ,
    /// Young's modulus.
    #[serde(rename = "E")]
    pub youngs: SQ,
    /// Poisson's ratio.
    pub nu: SQ,
}

/// `[driven]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrivenDoc {
    /// Driven nodes (they all follow the same prescribed acceleration).
    pub nodes: Spanned<Vec<SName>>,
}

/// `[[channel]]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelDoc {
    /// Channel label.
    pub name: SName,
    /// Node it sits on.
    pub node: SName,
}

/// `[[test_mass]]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestMassDoc {
    /// Label of the new node.
    pub name: Option<SName>,
    /// Mass.
    pub mass: SQ,
    /// The two nodes it is bolted between.
    pub between: Spanned<Vec<SName>>,
    /// Spring to each node (default `defaults.test_mass_k`, else k_85).
    pub k: Option<SQ>,
    /// Damper to each node (default `defaults.test_mass_c`, else c_85).
    pub c: Option<SQ>,
}

/// `[pin_joint]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinJointDoc {
    /// Node pairs of the pin-joint connections.
    pub connections: Spanned<Vec<Spanned<Vec<SName>>>>,
}

/// `[defaults]`
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DefaultsDoc {
    /// Spring between a test mass and each of its nodes.
    pub test_mass_k: Option<SQ>,
    /// Damper between a test mass and each of its nodes.
    pub test_mass_c: Option<SQ>,
}

/// `[shaker]`: ratings (Table 4.1) and the electromechanical constants of the drive path.
/// Every value is optional; what is missing is derived (see `model::shaker`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShakerDoc {
    /// Name of the shaker.
    pub name: Option<String>,
    /// What the controller drives: `voltage` (the physical drive path, default) or
    /// `acceleration` (the thesis's prescribed armature acceleration).
    pub drive: Option<SName>,
    /// Random force rating, rms.
    pub random_force_rms: Option<SQ>,
    /// Sine force rating, peak.
    pub sine_force_peak: Option<SQ>,
    /// Stroke, peak to peak.
    pub stroke_pp: Option<SQ>,
    /// Armature mass.
    pub armature_mass: Option<SQ>,
    /// Force constant Bl (N/A).
    pub force_constant: Option<SQ>,
    /// Coil resistance (ohm).
    pub coil_resistance: Option<SQ>,
    /// Coil inductance (H, mH, uH).
    pub coil_inductance: Option<SQ>,
    /// Suspension stiffness, total over the driven nodes.
    pub suspension_stiffness: Option<SQ>,
    /// Suspension damping, total.
    pub suspension_damping: Option<SQ>,
    /// Velocity rating, peak.
    pub velocity_peak: Option<SQ>,
    /// Mass of the shaker body (with `isolation_stiffness` and `isolation_damping`; without all
    /// three the body is grounded).
    pub body_mass: Option<SQ>,
    /// Isolation spring of the body to ground.
    pub isolation_stiffness: Option<SQ>,
    /// Isolation damper of the body to ground.
    pub isolation_damping: Option<SQ>,
    /// The power amplifier (`[shaker.amplifier]`; `preset = "TA130"` or `"TA360"` for Table
    /// 4.1's).
    pub amplifier: Option<AmplifierDoc>,
}

/// `[shaker.amplifier]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmplifierDoc {
    /// A preset whose values the others override (`TA130`, `TA360`).
    pub preset: Option<SName>,
    /// Name.
    pub name: Option<String>,
    /// `voltage` (u = gain × drive) or `current` (i = gain × drive).
    pub mode: Option<SName>,
    /// Gain, V/V (voltage mode) or A/V (current mode).
    pub gain: Option<SQ>,
    /// Rated output voltage, rms.
    pub voltage_rms: Option<SQ>,
    /// Output voltage, peak.
    pub voltage_peak: Option<SQ>,
    /// Rated output current, rms.
    pub current_rms: Option<SQ>,
    /// Output current, peak.
    pub current_peak: Option<SQ>,
    /// Rated apparent power (VA, kVA).
    pub power: Option<SQ>,
}
