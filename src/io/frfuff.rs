//! slipsim's transfer functions as UFF dataset 58 records (ASCII): one FRF record per channel,
//! response = the channel's label, reference = the control channel's label, both +X (see
//! [`super::uff58`] for the conventions). Channels in the thesis's load-path order.

use super::uff58::{Dof, Uff58, Uff58Error, frf_record};
use crate::frf::Frf;
use crate::model::load_path_order;

/// One FRF record per channel of `frf` (the control channel included, H ≡ 1).
///
/// # Errors
/// As [`frf_record`] (no lines), and [`Uff58Error::Unwritable`] for a label longer than the
/// 10 characters of the entity-name field.
pub fn frf_records(frf: &Frf) -> Result<Vec<Uff58>, Uff58Error> {
    let names: Vec<String> = frf.channels().map(|(n, _)| n.to_string()).collect();
    let mut out = Vec::with_capacity(names.len());
    for (i, name) in load_path_order(&names).iter().enumerate() {
        let ch = frf.channel(name).expect("from the list");
        for label in [name.as_str(), frf.control.as_str()] {
            if label.chars().count() > 10 {
                return Err(Uff58Error::Unwritable {
                    dataset: i,
                    field: "record 6 entity name",
                    problem: format!("label {label:?} is longer than 10 characters"),
                });
            }
        }
        out.push(frf_record(
            &frf.frequency_hz,
            &ch.h,
            Dof::x(name),
            Dof::x(&frf.control),
        )?);
    }
    Ok(out)
}

/// Write [`frf_records`] of `frf` to `path` (ASCII dataset 58, atomically).
///
/// # Errors
/// As [`frf_records`] and [`super::uff58::write_frfs`].
pub fn write_frf(path: &std::path::Path, frf: &Frf) -> Result<(), Uff58Error> {
    super::uff58::write_frfs(path, &frf_records(frf)?)
}
