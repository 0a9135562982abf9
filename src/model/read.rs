//! Stage 1 of reading a test description: the TOML text into the spanned [`FileDoc`], the
//! errors that name an item with its span ([`ModelError`]), and every quantity read with its
//! unit and held to physical sense (`q`, [`SENSE`]; unusual values are [`Unusual`] warnings,
//! handed out by [`take_unusual`]). Stage 2 is [`super::build`] (the lumped model) and
//! [`super::table`] (the FE table); both read through here.

use std::cell::RefCell;
use std::ops::Range;

use miette::{Diagnostic, NamedSource, SourceSpan};

use super::file::{FileDoc, Quantity, SQ};
use crate::units::{Dimension, UnitError, parse_with_unit};

/// What is wrong with a model file.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[non_exhaustive]
pub enum ModelError {
    /// TOML syntax, unknown field, wrong type.
    #[error("{message}")]
    #[diagnostic(code(slipsim::model::syntax))]
    Syntax {
        /// What the TOML reader said.
        message: String,
        /// Where.
        #[label("here")]
        span: Option<SourceSpan>,
    },
    /// A quantity could not be read.
    #[error("{what}: {error}")]
    #[diagnostic(code(slipsim::model::unit))]
    Quantity {
        /// Which field.
        what: String,
        /// Why.
        error: UnitError,
        /// Where.
        #[label("this value")]
        span: SourceSpan,
    },
    /// A value is out of its range.
    #[error("{what} must be {rule}, found {value}")]
    #[diagnostic(code(slipsim::model::range))]
    OutOfRange {
        /// Which field.
        what: String,
        /// The rule, e.g. "positive".
        rule: String,
        /// The value found (SI).
        value: f64,
        /// Where.
        #[label("this value")]
        span: SourceSpan,
    },
    /// A name used that no node has.
    #[error("unknown node `{name}` in {context}")]
    #[diagnostic(code(slipsim::model::unknown_node), help("known nodes: {known}"))]
    UnknownNode {
        /// The name.
        name: String,
        /// Where it is used.
        context: String,
        /// Known names.
        known: String,
        /// Where.
        #[label("no node of this name")]
        span: SourceSpan,
    },
    /// A label defined twice.
    #[error("duplicate {what} name `{name}`")]
    #[diagnostic(code(slipsim::model::duplicate))]
    Duplicate {
        /// Node or channel.
        what: String,
        /// The name.
        name: String,
        /// Second definition.
        #[label("defined again here")]
        span: SourceSpan,
        /// First definition.
        #[label("first defined here")]
        first: SourceSpan,
    },
    /// Something is structurally wrong with an item.
    #[error("{message}")]
    #[diagnostic(code(slipsim::model::invalid))]
    Invalid {
        /// What is wrong.
        message: String,
        /// Where.
        #[label("{label}")]
        span: SourceSpan,
        /// Label text.
        label: String,
    },
    /// Part of the structure is not connected to the driven nodes.
    #[error(
        "node `{name}` is not connected to the driven nodes ({driven}): the free part of the stiffness matrix is singular"
    )]
    #[diagnostic(
        code(slipsim::model::disconnected),
        help("connect it with a spring, or remove it")
    )]
    Disconnected {
        /// A disconnected node.
        name: String,
        /// The driven nodes.
        driven: String,
        /// Where the node is defined.
        #[label("not connected")]
        span: SourceSpan,
    },
}

/// A value that is possible but unusual: reported as a warning, the model is built.
#[derive(Debug, Clone, thiserror::Error, Diagnostic)]
#[error("{what} = {value:e} {unit} is unusual ({why}); check it")]
#[diagnostic(code(slipsim::model::unusual), severity(Warning))]
pub struct Unusual {
    /// Which field.
    pub what: String,
    /// The value (SI).
    pub value: f64,
    /// Its SI unit.
    pub unit: &'static str,
    /// Which bound it passed.
    pub why: String,
    /// Where.
    #[label("this value")]
    pub span: SourceSpan,
}

/// Bounds of physical sense for one dimension, SI: beyond `error_*` a value is an error, beyond
/// `warn_*` (inside the error bounds) a warning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SenseBounds {
    /// The dimension.
    pub dim: Dimension,
    /// Its SI unit, for messages.
    pub unit: &'static str,
    /// A non-zero |value| below this is an error.
    pub error_below: f64,
    /// A |value| above this is an error.
    pub error_above: f64,
    /// A non-zero |value| below this is unusual.
    pub warn_below: f64,
    /// A |value| above this is unusual.
    pub warn_above: f64,
}

/// The bounds of physical sense. Masses: below 1 g no lumped node of a shaker or table means
/// anything (an accelerometer weighs a few grams), above 10⁶ kg (1000 t) no shaker moves it;
/// unusual below 10 g and above 100 t. Stiffness |k|: above 10¹⁴ N/m (a steel bar 1 m² in
/// section and 2 mm long) no joint or plate of a slip table is that stiff, and the dynamic
/// stiffness at control frequencies is lost to round-off against the table's springs (≈ 10⁹);
/// unusual above 10¹² N/m. Damping: above 10¹¹ kg/s, five times the critical damping 2√(km) of
/// the largest mass on the stiffest spring (2·10¹⁰); unusual above 10⁸ kg/s (the thesis's
/// dampers are ≈ 10³–10⁴). Zero is left to each field's own rule (a connection may have k = 0,
/// a node mass 0 with plate shares).
pub const SENSE: [SenseBounds; 3] = [
    SenseBounds {
        dim: Dimension::Mass,
        unit: "kg",
        error_below: 1e-3,
        error_above: 1e6,
        warn_below: 1e-2,
        warn_above: 1e5,
    },
    SenseBounds {
        dim: Dimension::Stiffness,
        unit: "N/m",
        error_below: 0.0,
        error_above: 1e14,
        warn_below: 0.0,
        warn_above: 1e12,
    },
    SenseBounds {
        dim: Dimension::Damping,
        unit: "kg/s",
        error_below: 0.0,
        error_above: 1e11,
        warn_below: 0.0,
        warn_above: 1e8,
    },
];

thread_local! {
    /// Warnings of the file being read on this thread (see [`take_unusual`]).
    static UNUSUAL: RefCell<Vec<Unusual>> = const { RefCell::new(Vec::new()) };
}

/// The unusual values met since the last call on this thread (by [`load_str`](super::build::load_str) and the hybrid
/// loader, in file order), for the caller to show with the file's text.
pub fn take_unusual() -> Vec<Unusual> {
    UNUSUAL.with(|u| std::mem::take(&mut *u.borrow_mut()))
}

/// Hold `v` (SI, of `dim`) to [`SENSE`]: an error beyond the error bounds, a warning recorded
/// beyond the warning bounds.
pub(crate) fn sense(
    v: f64,
    dim: Dimension,
    what: &str,
    span: SourceSpan,
) -> Result<f64, ModelError> {
    let Some(b) = SENSE.iter().find(|b| b.dim == dim) else {
        return Ok(v);
    };
    let a = v.abs();
    let fmt = |x: f64| format!("{x:e} {}", b.unit);
    if a > b.error_above || (a > 0.0 && a < b.error_below) {
        let bound = if a > b.error_above {
            format!("above {}", fmt(b.error_above))
        } else {
            format!("below {}", fmt(b.error_below))
        };
        return Err(ModelError::Invalid {
            message: format!(
                "{what} = {} is {bound} in size: outside physical sense for a shaker and slip table",
                fmt(v)
            ),
            span,
            label: "this value".into(),
        });
    }
    if a > b.warn_above || (a > 0.0 && a < b.warn_below) {
        let why = if a > b.warn_above {
            format!("above {}", fmt(b.warn_above))
        } else {
            format!("below {}", fmt(b.warn_below))
        };
        UNUSUAL.with(|u| {
            u.borrow_mut().push(Unusual {
                what: what.to_string(),
                value: v,
                unit: b.unit,
                why,
                span,
            })
        });
    }
    Ok(v)
}

pub(crate) fn sp(r: Range<usize>) -> SourceSpan {
    (r.start, r.end - r.start).into()
}

/// Stage 1 of reading: the TOML text into the spanned [`FileDoc`], with the named source that
/// every later error attaches.
pub(crate) fn parse_doc(
    text: &str,
    name: &str,
) -> Result<(FileDoc, NamedSource<String>), miette::Report> {
    let source = NamedSource::new(name, text.to_string());
    let doc: FileDoc = toml::from_str(text).map_err(|e| {
        miette::Report::new(ModelError::Syntax {
            message: e.message().to_string(),
            span: e.span().map(sp),
        })
        .with_source_code(source.clone())
    })?;
    Ok((doc, source))
}

/// Read a quantity of `dim` with its unit: a bare number (`mass = 85` or `mass = "85"`) is
/// refused with the expected unit named, unless `dim` is a pure number
/// ([`Dimension::needs_unit`]: Poisson's ratio, the crest factor).
pub(crate) fn q(v: &SQ, dim: Dimension, what: &str) -> Result<f64, ModelError> {
    let r = match v.get_ref() {
        Quantity::Number(x) if !x.is_finite() => Err(UnitError::NotFinite {
            text: x.to_string(),
        }),
        Quantity::Number(x) if dim.needs_unit() => Err(UnitError::MissingUnit {
            text: x.to_string(),
            expected: dim,
        }),
        Quantity::Number(x) => Ok(*x),
        Quantity::Text(t) => parse_with_unit(t, dim),
    };
    let x = r.map_err(|error| ModelError::Quantity {
        what: what.to_string(),
        error,
        span: sp(v.span()),
    })?;
    sense(x, dim, what, sp(v.span()))
}
