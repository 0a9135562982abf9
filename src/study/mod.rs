//! Studies: investigations made of many analyses of one assembly. [`thesis`] reruns the
//! configurations of the thesis's chapter 6 (control location, test masses, pin-joint stiffness,
//! the slide-and-bang joint), computes each one's closed-form transfer functions, notches and
//! closed-loop run, and checks every finding of §6 and §7.1 against the numbers.
//!
//! Numerics only: the report (markdown, figures) is [`crate::report::study_report`], the runner
//! `slipsim study thesis` is [`crate::cli::study`].

pub mod thesis;

pub use thesis::{
    Finding, Scenario, ScenarioResult, Study, StudyError, StudyParams, Verdict, run_study,
    scenario_seed, thesis_scenarios,
};
