//! Studies built on the model and its frequency response: the thesis's calibration of the model
//! to measured transfer functions (§5.2.2–5.2.3) and the correlation of model and test (§6).
//! No I/O here: measured data arrive as plain structs, results leave as plain structs.

pub mod calibrate;
