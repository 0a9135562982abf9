//! Units at the boundary.
//!
//! Every quantity in a slipsim file is a string with its unit (`"6.5 Msi"`, `"56 lb"`,
//! `"0.001 g^2/Hz"`, `"3 dB"`); only pure numbers (Poisson's ratio, the crest factor) are bare.
//! [`parse_with_unit`] turns such a string into the SI value for an expected [`Dimension`] and
//! refuses a bare number; [`parse_quantity`] takes a bare number as SI, for the command-line flags
//! whose unit is in their documented name (`--fs HZ`, `--band LO:HI` in Hz, `--gap M`). A unit of
//! the wrong dimension or an unknown unit is an error that names the unit (and the likely one
//! meant: `lbs` is `lb`). The lookup knows the field's dimension: `h` is an hour in a time, `H` a
//! henry in an inductance. Times: `s`, `ms`, `us` (`µs`), `min`, `h`. Inside the library everything is SI: kg, N, m, Pa, N/m, kg/s (N·s/m),
//! Hz, s, m/s² and (m/s²)²/Hz; decibels are plain dB (10·log10 of a power ratio) and slopes dB/oct.
//! Output converts back (g, lbf, in) only at the edge, with the constants defined here.

use std::fmt;

use crate::math;

/// Standard gravity, m/s² per g.
pub const G: f64 = 9.80665;
/// Avoirdupois pound, kg.
pub const LB: f64 = 0.453_592_37;
/// Pound-force, N.
pub const LBF: f64 = LB * G;
/// Inch, m.
pub const INCH: f64 = 0.0254;
/// Foot, m.
pub const FOOT: f64 = 0.3048;
/// Pound-force per square inch, Pa.
pub const PSI: f64 = LBF / (INCH * INCH);

/// The physical dimension a file field expects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// kg
    Mass,
    /// N
    Force,
    /// m
    Length,
    /// Pa
    Pressure,
    /// N/m
    Stiffness,
    /// kg/s = N·s/m
    Damping,
    /// Hz
    Frequency,
    /// s
    Time,
    /// m/s²
    Acceleration,
    /// (m/s²)²/Hz
    AccelPsd,
    /// dB (a level ratio)
    Decibel,
    /// dB/octave (a spectral slope)
    DbPerOctave,
    /// a pure number
    Ratio,
    /// m/s
    Velocity,
    /// Ω (V/A)
    Resistance,
    /// H (V·s/A)
    Inductance,
    /// V
    Voltage,
    /// A
    Current,
    /// VA (W for real power)
    Power,
    /// N/A (= V·s/m, the motor constant Bl)
    ForceConstant,
    /// V/V (an amplifier's voltage gain)
    VoltageGain,
    /// A/V (a current-mode amplifier's transconductance)
    Transconductance,
    /// kg/m³
    Density,
    /// N/m³ (a stiffness per unit area, e.g. of an oil film)
    StiffnessPerArea,
    /// N·s/m³ (a damping per unit area)
    DampingPerArea,
    /// Pa·s (dynamic viscosity)
    Viscosity,
}

impl Dimension {
    /// The SI unit written out, for messages.
    pub fn si_unit(self) -> &'static str {
        match self {
            Dimension::Mass => "kg",
            Dimension::Force => "N",
            Dimension::Length => "m",
            Dimension::Pressure => "Pa",
            Dimension::Stiffness => "N/m",
            Dimension::Damping => "kg/s",
            Dimension::Frequency => "Hz",
            Dimension::Time => "s",
            Dimension::Acceleration => "m/s^2",
            Dimension::AccelPsd => "(m/s^2)^2/Hz",
            Dimension::Decibel => "dB",
            Dimension::DbPerOctave => "dB/oct",
            Dimension::Ratio => "(none)",
            Dimension::Velocity => "m/s",
            Dimension::Resistance => "ohm",
            Dimension::Inductance => "H",
            Dimension::Voltage => "V",
            Dimension::Current => "A",
            Dimension::Power => "VA",
            Dimension::ForceConstant => "N/A",
            Dimension::VoltageGain => "V/V",
            Dimension::Transconductance => "A/V",
            Dimension::Density => "kg/m^3",
            Dimension::StiffnessPerArea => "N/m^3",
            Dimension::DampingPerArea => "N*s/m^3",
            Dimension::Viscosity => "Pa*s",
        }
    }
    fn name(self) -> &'static str {
        match self {
            Dimension::Mass => "mass",
            Dimension::Force => "force",
            Dimension::Length => "length",
            Dimension::Pressure => "pressure or modulus",
            Dimension::Stiffness => "stiffness",
            Dimension::Damping => "damping",
            Dimension::Frequency => "frequency",
            Dimension::Time => "time",
            Dimension::Acceleration => "acceleration",
            Dimension::AccelPsd => "acceleration PSD",
            Dimension::Decibel => "level",
            Dimension::DbPerOctave => "slope",
            Dimension::Ratio => "ratio",
            Dimension::Velocity => "velocity",
            Dimension::Resistance => "resistance",
            Dimension::Inductance => "inductance",
            Dimension::Voltage => "voltage",
            Dimension::Current => "current",
            Dimension::Power => "power",
            Dimension::ForceConstant => "force constant",
            Dimension::VoltageGain => "voltage gain",
            Dimension::Transconductance => "transconductance",
            Dimension::Density => "density",
            Dimension::StiffnessPerArea => "stiffness per area",
            Dimension::DampingPerArea => "damping per area",
            Dimension::Viscosity => "viscosity",
        }
    }
}

impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The unit table: spelling, dimension, and the factor that turns one of it into SI. Spellings
/// are compared after [`normalize_unit`] (lower case, spaces removed, `·`, `.` and `*` the same,
/// `²` as `^2`), so two entries may share a spelling only if they measure different things:
/// `h` is an hour in a time field and `H` a henry in an inductance field ([`parse_quantity`]
/// picks the entry of the expected dimension).
const UNITS: &[(&str, Dimension, f64)] = &[
    ("kg", Dimension::Mass, 1.0),
    ("lb", Dimension::Mass, LB),
    ("lbm", Dimension::Mass, LB),
    ("N", Dimension::Force, 1.0),
    ("kN", Dimension::Force, 1e3),
    ("lbf", Dimension::Force, LBF),
    ("m", Dimension::Length, 1.0),
    ("mm", Dimension::Length, 1e-3),
    ("cm", Dimension::Length, 1e-2),
    ("in", Dimension::Length, INCH),
    ("ft", Dimension::Length, FOOT),
    ("Pa", Dimension::Pressure, 1.0),
    ("kPa", Dimension::Pressure, 1e3),
    ("MPa", Dimension::Pressure, 1e6),
    ("GPa", Dimension::Pressure, 1e9),
    ("psi", Dimension::Pressure, PSI),
    ("ksi", Dimension::Pressure, 1e3 * PSI),
    ("Msi", Dimension::Pressure, 1e6 * PSI),
    ("N/m", Dimension::Stiffness, 1.0),
    ("N/mm", Dimension::Stiffness, 1e3),
    ("lbf/in", Dimension::Stiffness, LBF / INCH),
    ("lb/in", Dimension::Stiffness, LBF / INCH),
    ("kg/s", Dimension::Damping, 1.0),
    ("N*s/m", Dimension::Damping, 1.0),
    ("Ns/m", Dimension::Damping, 1.0),
    ("lbf*s/in", Dimension::Damping, LBF / INCH),
    ("Hz", Dimension::Frequency, 1.0),
    ("kHz", Dimension::Frequency, 1e3),
    ("s", Dimension::Time, 1.0),
    ("ms", Dimension::Time, 1e-3),
    ("us", Dimension::Time, 1e-6),
    ("µs", Dimension::Time, 1e-6),
    ("μs", Dimension::Time, 1e-6),
    ("min", Dimension::Time, 60.0),
    ("h", Dimension::Time, 3600.0),
    ("g", Dimension::Acceleration, G),
    ("m/s^2", Dimension::Acceleration, 1.0),
    ("m/s2", Dimension::Acceleration, 1.0),
    ("g^2/Hz", Dimension::AccelPsd, G * G),
    ("g2/Hz", Dimension::AccelPsd, G * G),
    ("(m/s^2)^2/Hz", Dimension::AccelPsd, 1.0),
    ("dB", Dimension::Decibel, 1.0),
    ("dB/oct", Dimension::DbPerOctave, 1.0),
    ("dB/octave", Dimension::DbPerOctave, 1.0),
    ("m/s", Dimension::Velocity, 1.0),
    ("mm/s", Dimension::Velocity, 1e-3),
    ("in/s", Dimension::Velocity, INCH),
    ("ips", Dimension::Velocity, INCH),
    ("ohm", Dimension::Resistance, 1.0),
    ("ohms", Dimension::Resistance, 1.0),
    ("Ω", Dimension::Resistance, 1.0),
    ("mohm", Dimension::Resistance, 1e-3),
    ("H", Dimension::Inductance, 1.0),
    ("mH", Dimension::Inductance, 1e-3),
    ("uH", Dimension::Inductance, 1e-6),
    ("µH", Dimension::Inductance, 1e-6),
    ("μH", Dimension::Inductance, 1e-6),
    ("V", Dimension::Voltage, 1.0),
    ("mV", Dimension::Voltage, 1e-3),
    ("kV", Dimension::Voltage, 1e3),
    ("A", Dimension::Current, 1.0),
    ("mA", Dimension::Current, 1e-3),
    ("kA", Dimension::Current, 1e3),
    ("VA", Dimension::Power, 1.0),
    ("kVA", Dimension::Power, 1e3),
    ("W", Dimension::Power, 1.0),
    ("kW", Dimension::Power, 1e3),
    ("N/A", Dimension::ForceConstant, 1.0),
    ("lbf/A", Dimension::ForceConstant, LBF),
    ("V*s/m", Dimension::ForceConstant, 1.0),
    ("V/V", Dimension::VoltageGain, 1.0),
    ("A/V", Dimension::Transconductance, 1.0),
    ("kg/m^3", Dimension::Density, 1.0),
    ("kg/m3", Dimension::Density, 1.0),
    ("g/cm^3", Dimension::Density, 1e3),
    ("g/cm3", Dimension::Density, 1e3),
    ("lb/in^3", Dimension::Density, LB / (INCH * INCH * INCH)),
    ("lb/in3", Dimension::Density, LB / (INCH * INCH * INCH)),
    ("lbm/in^3", Dimension::Density, LB / (INCH * INCH * INCH)),
    ("lb/ft^3", Dimension::Density, LB / (FOOT * FOOT * FOOT)),
    ("N/m^3", Dimension::StiffnessPerArea, 1.0),
    ("N/m3", Dimension::StiffnessPerArea, 1.0),
    (
        "lbf/in^3",
        Dimension::StiffnessPerArea,
        LBF / (INCH * INCH * INCH),
    ),
    ("N*s/m^3", Dimension::DampingPerArea, 1.0),
    ("Ns/m^3", Dimension::DampingPerArea, 1.0),
    (
        "lbf*s/in^3",
        Dimension::DampingPerArea,
        LBF / (INCH * INCH * INCH),
    ),
    ("Pa*s", Dimension::Viscosity, 1.0),
    ("cP", Dimension::Viscosity, 1e-3),
];

/// Why a quantity string could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UnitError {
    /// No number at the start of the string.
    #[error("`{text}` is not a number with a unit (expected e.g. `12.5 {unit}`)", unit = .expected.si_unit())]
    NotANumber {
        /// The text as given.
        text: String,
        /// The dimension the field expects.
        expected: Dimension,
    },
    /// A bare number where the field needs a unit ([`parse_with_unit`]).
    #[error(
        "`{text}` has no unit: write the {expected} with one, e.g. `{text} {unit}` (units: {units})",
        unit = .expected.si_unit(),
        units = units_of(*.expected).join(", ")
    )]
    MissingUnit {
        /// The number as given.
        text: String,
        /// The dimension the field expects.
        expected: Dimension,
    },
    /// The unit is not in the table.
    #[error(
        "unknown unit `{unit}`{}",
        match suggestion {
            Some(s) => format!(": did you mean `{s}`?"),
            None => format!(" for a {expected} (units: {})", units_of(*expected).join(", ")),
        }
    )]
    UnknownUnit {
        /// The unit as written.
        unit: String,
        /// The dimension the field expects.
        expected: Dimension,
        /// A unit of that dimension the spelling is probably meant as (`lbs`: `lb`).
        suggestion: Option<&'static str>,
    },
    /// The unit exists but measures something else.
    #[error("unit `{unit}` is a {found}, but a {expected} is expected (units: {})", units_of(*expected).join(", "))]
    WrongDimension {
        /// The unit as written.
        unit: String,
        /// What the unit measures.
        found: Dimension,
        /// The dimension the field expects.
        expected: Dimension,
    },
    /// The value is NaN or infinite.
    #[error("`{text}` is not a finite number")]
    NotFinite {
        /// The text as given.
        text: String,
    },
}

impl Dimension {
    /// Whether a value of this dimension must carry its unit in a test file and in the flags
    /// that require one ([`parse_with_unit`]). Only pure numbers ([`Dimension::Ratio`]: Poisson's
    /// ratio, the crest factor) go without; a level in dB and a slope in dB/oct carry theirs, so
    /// that a linear ratio is never read as decibels.
    pub fn needs_unit(self) -> bool {
        self != Dimension::Ratio
    }
}

/// A spelling normalized for comparison: lower case, white space removed, `·` and `.` as `*`,
/// `²` as `^2`.
fn normalize_unit(u: &str) -> String {
    u.chars()
        .filter(|c| !c.is_whitespace())
        .map(|c| if c == '·' || c == '.' { '*' } else { c })
        .collect::<String>()
        .to_lowercase()
        .replace("²", "^2")
}

/// The spellings of `dim` in the table, for messages (a mass in grams is written `gram`).
pub fn units_of(dim: Dimension) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = UNITS
        .iter()
        .filter(|(_, d, _)| *d == dim)
        .map(|&(name, _, _)| name)
        .collect();
    if dim == Dimension::Mass {
        out.push("gram");
    }
    out
}

/// Look a unit spelling up: its dimension and SI factor. A spelling two dimensions share (`h`:
/// hour or henry) gives the first entry; [`lookup_unit_for`] picks by the expected dimension.
pub fn lookup_unit(unit: &str) -> Option<(Dimension, f64)> {
    let key = normalize_unit(unit);
    UNITS
        .iter()
        .find(|(name, _, _)| normalize_unit(name) == key)
        .map(|&(_, d, f)| (d, f))
}

/// Look a unit spelling up for a field of dimension `expected`: the entry of that dimension
/// when the spelling has one (`h` in a time field is an hour, `H` in an inductance field a
/// henry), else the first entry of the spelling (a unit of the wrong dimension), else `None`.
/// A mass in grams is `gram` (`g` is the standard acceleration).
pub fn lookup_unit_for(unit: &str, expected: Dimension) -> Option<(Dimension, f64)> {
    let key = normalize_unit(unit);
    if expected == Dimension::Mass && key == "gram" {
        return Some((Dimension::Mass, 1e-3));
    }
    UNITS
        .iter()
        .find(|(name, d, _)| *d == expected && normalize_unit(name) == key)
        .map(|&(_, d, f)| (d, f))
        .or_else(|| lookup_unit(unit))
}

/// The unit of `expected` a spelling not in the table probably means: a plural (`lbs`, `kgs`,
/// `mins`) or a common long form (`sec`, `hr`, `hour`, `pound`).
fn suggest(unit: &str, expected: Dimension) -> Option<&'static str> {
    const LONG: &[(&str, &str)] = &[
        ("sec", "s"),
        ("secs", "s"),
        ("second", "s"),
        ("seconds", "s"),
        ("msec", "ms"),
        ("usec", "us"),
        ("hr", "h"),
        ("hrs", "h"),
        ("hour", "h"),
        ("hours", "h"),
        ("minute", "min"),
        ("minutes", "min"),
        ("pound", "lb"),
        ("pounds", "lb"),
        ("kilogram", "kg"),
        ("kilograms", "kg"),
        ("grams", "gram"),
        ("inch", "in"),
        ("inches", "in"),
        ("hertz", "Hz"),
    ];
    let key = normalize_unit(unit);
    let known = units_of(expected);
    let of_expected = |k: &str| {
        known
            .iter()
            .copied()
            .find(|name| normalize_unit(name) == normalize_unit(k))
    };
    if let Some(&(_, to)) = LONG.iter().find(|(from, _)| *from == key)
        && let Some(name) = of_expected(to)
    {
        return Some(name);
    }
    key.strip_suffix('s').and_then(of_expected)
}

/// Parse `"<number> [unit]"` into SI for the expected dimension. A bare number is SI (the
/// command-line flags whose unit is in their documented name: `--fs HZ`, `--gap M`); a test
/// file's quantities and the flags that need a unit are read by [`parse_with_unit`].
///
/// ```
/// use slipsim::units::{parse_quantity, Dimension};
/// let e = parse_quantity("6.5 Msi", Dimension::Pressure).unwrap();
/// assert!((e - 4.4816e10).abs() < 1e7);
/// assert_eq!(parse_quantity("1 h", Dimension::Time).unwrap(), 3600.0);
/// assert_eq!(parse_quantity("1 H", Dimension::Inductance).unwrap(), 1.0);
/// ```
pub fn parse_quantity(text: &str, expected: Dimension) -> Result<f64, UnitError> {
    let (value, unit) = split_number(text, expected)?;
    if unit.is_empty() {
        return Ok(value);
    }
    match lookup_unit_for(unit, expected) {
        None => Err(UnitError::UnknownUnit {
            unit: unit.to_string(),
            expected,
            suggestion: suggest(unit, expected),
        }),
        Some((d, f)) if d == expected => Ok(value * f),
        Some((d, _)) => Err(UnitError::WrongDimension {
            unit: unit.to_string(),
            found: d,
            expected,
        }),
    }
}

/// [`parse_quantity`], but a bare number is refused ([`UnitError::MissingUnit`]) unless the
/// dimension is a pure number ([`Dimension::needs_unit`]).
///
/// ```
/// use slipsim::units::{parse_with_unit, Dimension, UnitError};
/// assert_eq!(parse_with_unit("38.6 kg", Dimension::Mass).unwrap(), 38.6);
/// assert!(matches!(parse_with_unit("85", Dimension::Mass), Err(UnitError::MissingUnit { .. })));
/// assert_eq!(parse_with_unit("0.3", Dimension::Ratio).unwrap(), 0.3);
/// ```
pub fn parse_with_unit(text: &str, expected: Dimension) -> Result<f64, UnitError> {
    let (_, unit) = split_number(text, expected)?;
    if unit.is_empty() && expected.needs_unit() {
        return Err(UnitError::MissingUnit {
            text: text.trim().to_string(),
            expected,
        });
    }
    parse_quantity(text, expected)
}

/// The number at the start of `text` (the longest prefix that parses as f64, finite) and the
/// rest, trimmed.
fn split_number(text: &str, expected: Dimension) -> Result<(f64, &str), UnitError> {
    let t = text.trim();
    let mut split = 0;
    for (i, _) in t.char_indices().chain(std::iter::once((t.len(), ' '))) {
        if t[..i].parse::<f64>().is_ok() {
            split = i;
        }
    }
    // "1e" would parse up to "1"; that is fine. Forbid the empty prefix.
    if split == 0 {
        return Err(UnitError::NotANumber {
            text: text.to_string(),
            expected,
        });
    }
    let value: f64 = t[..split].parse().expect("prefix parsed above");
    if !value.is_finite() {
        return Err(UnitError::NotFinite {
            text: text.to_string(),
        });
    }
    Ok((value, t[split..].trim()))
}

/// Convert a power ratio to dB.
pub fn db_power(ratio: f64) -> f64 {
    10.0 * math::log10(ratio)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    #[test]
    fn every_unit_the_issue_names_parses() {
        let cases = [
            ("1 kg", Dimension::Mass, 1.0),
            ("56 lb", Dimension::Mass, 56.0 * LB),
            ("1 N", Dimension::Force, 1.0),
            ("8000 lbf", Dimension::Force, 8000.0 * LBF),
            ("2 m", Dimension::Length, 2.0),
            ("5 mm", Dimension::Length, 5e-3),
            ("2 in", Dimension::Length, 0.0508),
            ("1 ft", Dimension::Length, 0.3048),
            ("1 Pa", Dimension::Pressure, 1.0),
            ("1 MPa", Dimension::Pressure, 1e6),
            ("1 GPa", Dimension::Pressure, 1e9),
            ("1 psi", Dimension::Pressure, 6894.757293168361),
            ("1 ksi", Dimension::Pressure, 6894757.293168361),
            ("6.5 Msi", Dimension::Pressure, 6.5e6 * 6894.757293168361),
            ("1 N/m", Dimension::Stiffness, 1.0),
            ("1 lbf/in", Dimension::Stiffness, 175.12683524647636),
            ("1 kg/s", Dimension::Damping, 1.0),
            ("1 lbf*s/in", Dimension::Damping, 175.12683524647636),
            ("2000 Hz", Dimension::Frequency, 2000.0),
            ("300 s", Dimension::Time, 300.0),
            ("1 g", Dimension::Acceleration, 9.80665),
            (
                "0.001 g^2/Hz",
                Dimension::AccelPsd,
                0.001 * 9.80665 * 9.80665,
            ),
            ("-12 dB", Dimension::Decibel, -12.0),
            ("70 dB/oct", Dimension::DbPerOctave, 70.0),
            ("1.6247e9", Dimension::Stiffness, 1.6247e9),
            ("4.3865e10 N/m", Dimension::Stiffness, 4.3865e10),
            ("56lb", Dimension::Mass, 56.0 * LB),
            ("0.22 ohm", Dimension::Resistance, 0.22),
            ("0.22 Ω", Dimension::Resistance, 0.22),
            ("22 uH", Dimension::Inductance, 22e-6),
            ("0.022 mH", Dimension::Inductance, 22e-6),
            ("120 V", Dimension::Voltage, 120.0),
            ("267 A", Dimension::Current, 267.0),
            ("32 kVA", Dimension::Power, 32e3),
            ("133 N/A", Dimension::ForceConstant, 133.0),
            ("30 lbf/A", Dimension::ForceConstant, 30.0 * LBF),
            ("70 in/s", Dimension::Velocity, 70.0 * INCH),
            ("1.8 m/s", Dimension::Velocity, 1.8),
            ("17 V/V", Dimension::VoltageGain, 17.0),
            ("25 A/V", Dimension::Transconductance, 25.0),
            (
                "0.065 lb/in^3",
                Dimension::Density,
                0.065 * 27679.904710203125,
            ),
            ("1800 kg/m^3", Dimension::Density, 1800.0),
            ("1.8 g/cm^3", Dimension::Density, 1800.0),
            ("2e11 N/m^3", Dimension::StiffnessPerArea, 2e11),
            ("1 lbf/in^3", Dimension::StiffnessPerArea, 271447.1375263134),
            ("1e5 N*s/m^3", Dimension::DampingPerArea, 1e5),
            ("0.0275 Pa*s", Dimension::Viscosity, 0.0275),
            ("32 cP", Dimension::Viscosity, 0.032),
        ];
        for (text, dim, want) in cases {
            let got = parse_quantity(text, dim).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert!(close(got, want), "{text}: expected {want}, found {got}");
        }
    }

    #[test]
    fn wrong_and_unknown_units_are_errors() {
        assert!(matches!(
            parse_quantity("3 furlong", Dimension::Length),
            Err(UnitError::UnknownUnit { .. })
        ));
        assert!(matches!(
            parse_quantity("3 kg", Dimension::Length),
            Err(UnitError::WrongDimension { .. })
        ));
        assert!(matches!(
            parse_quantity("kg", Dimension::Mass),
            Err(UnitError::NotANumber { .. })
        ));
        assert!(matches!(
            parse_quantity("inf kg", Dimension::Mass),
            Err(UnitError::NotFinite { .. })
        ));
    }

    #[test]
    fn time_units_and_the_dimension_decides_h() {
        let cases = [
            ("1 h", Dimension::Time, 3600.0),
            ("4h", Dimension::Time, 14400.0),
            ("5 min", Dimension::Time, 300.0),
            ("250 ms", Dimension::Time, 0.25),
            ("125 us", Dimension::Time, 125e-6),
            ("125 µs", Dimension::Time, 125e-6),
            ("1 H", Dimension::Inductance, 1.0),
            ("22.5 uH", Dimension::Inductance, 22.5e-6),
            ("1 mH", Dimension::Inductance, 1e-3),
        ];
        for (text, dim, want) in cases {
            let got = parse_with_unit(text, dim).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert!(close(got, want), "{text}: expected {want}, found {got}");
        }
        // The entry of the other dimension is no fallback: an hour is no inductance's unit
        // unless the field is an inductance, and the other way round.
        assert_eq!(
            parse_quantity("1 h", Dimension::Mass),
            Err(UnitError::WrongDimension {
                unit: "h".into(),
                found: Dimension::Time,
                expected: Dimension::Mass
            })
        );
    }

    #[test]
    fn a_bare_number_needs_a_unit_unless_it_is_a_pure_number() {
        for dim in [
            Dimension::Mass,
            Dimension::Time,
            Dimension::Decibel,
            Dimension::Stiffness,
            Dimension::AccelPsd,
        ] {
            assert_eq!(
                parse_with_unit("85", dim),
                Err(UnitError::MissingUnit {
                    text: "85".into(),
                    expected: dim
                }),
                "{dim}"
            );
            assert_eq!(parse_quantity("85", dim), Ok(85.0), "{dim}");
        }
        assert_eq!(parse_with_unit("0.35", Dimension::Ratio), Ok(0.35));
        let msg = parse_with_unit("85", Dimension::Mass)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("no unit") && msg.contains("kg, lb"), "{msg}");
    }

    #[test]
    fn plurals_and_long_forms_are_suggested() {
        for (unit, dim, want) in [
            ("lbs", Dimension::Mass, "lb"),
            ("kgs", Dimension::Mass, "kg"),
            ("mins", Dimension::Time, "min"),
            ("sec", Dimension::Time, "s"),
            ("hours", Dimension::Time, "h"),
        ] {
            let e = parse_with_unit(&format!("56 {unit}"), dim).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("unknown unit `{unit}`: did you mean `{want}`?"),
                "{unit}"
            );
        }
        let e = parse_with_unit("3 furlong", Dimension::Length).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown unit `furlong` for a length (units: m, mm, cm, in, ft)"
        );
    }
}
