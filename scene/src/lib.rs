//! `slurry-scene`: the scene of a run as the user describes it and as it will run.
//!
//! - [`config`]: the TOML config (SI units), its defaults (Table 1 of the paper),
//!   `--set KEY=VALUE` overrides and range checks;
//! - [`plan`]: what a config resolves to (steps, sub-cycling, the handshake scene);
//! - [`analysis`]: what the scene needs and may skip, with the reason for each decision.

pub mod analysis;
pub mod config;
pub mod plan;
