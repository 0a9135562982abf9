//! Closed-loop random vibration control: the GenRad 2514 algorithm of thesis §4.2.3
//! (Eqs 4.1–4.3) on top of the time simulation ([`crate::sim`]) and the spectral estimates
//! ([`crate::dsp`]).
//!
//! Conventions. Spectra are one-sided PSDs in (m/s²)²/Hz inside and g²/Hz in results; the control
//! lines are k·Δf, k = 1..=lines, with Δf = bandwidth/lines (5 Hz for Table 4.4); the sample rate
//! is 2.56 × bandwidth and a frame holds 2.56 × lines samples (5120 Hz, 1024). Levels are in dB of
//! power re full level. The drive is volts into the power amplifier (the physical drive path,
//! [`crate::model::shaker`]) or, on the ideal shaker, the armature (driven-node) acceleration.
//! Control errors are 10·log10(C^E/R) per line.
//!
//! The files follow Figure 4-1: [`rig`] (drive synthesis, structure + shaker + amplifier,
//! sensors), [`analyzer`] (loop spectra and figures), [`equalize`] (the law, Eqs 4.1–4.3),
//! [`supervisor`] (tolerances, limits, level schedule), and [`run`] (the loop); [`stop`] is the
//! operator's stop button (Ctrl-C). [`demand`] is the equalized drive in closed form (the drive
//! the law converges to on the linear model), what the advisor ranks with and `spec` checks
//! against the rig's ratings before a run.

pub mod analyzer;
pub mod demand;
pub mod equalize;
pub mod options;
pub mod reference;
pub mod rig;
pub mod run;
pub mod spec;
pub mod stop;
pub mod summary;
pub mod supervisor;

pub use run::{
    PretestGain, RunError, RunOptions, RunResult, Status, Synthesis, run_assembly, run_test,
    run_test_hybrid,
};
pub use spec::{GrmsLimit, SlopeExtension, SpecError, SpecOverrides, Strategy, TestSpec};
