//! One solver replayed alone against a recorded trace (`fluid --replay TRACE`,
//! `dem --replay TRACE`): fed the partner's recorded data, it must produce the recorded
//! output and diagnostics. This is how a user debugs one side under a debugger without the
//! other: no coupler, no partner, no shared memory.
//!
//! The replay follows the recorded commands to this solver in order. Hello sets it up from
//! the trace's own copy of the config (written into the replay folder, where its output
//! goes too); each Advance gets the partner's recorded data of its `input_step`; after it,
//! every published record and every diagnostic (the timings excepted) is compared with the
//! recording, bit for bit (our solvers are deterministic, `docs/reliability.md`). The first
//! difference is reported with its step, the quantity and both values. Checkpoint commands
//! are skipped (the replay must not touch the run's checkpoints).

use std::collections::HashMap;
use std::path::Path;

use serde::Serialize;
use serde_json::Value;

use crate::messages::{CommandKind, ParticleKinematics, ParticleLoad, Scene, Status, Text};
use crate::serve::{Resume, SolverSide};
use crate::trace::{Entry, Side, Trace};

/// What a solver reads and publishes, as recorded in a trace.
pub trait Recorded: Sized + Serialize {
    /// The name of this data in messages ("kinematics", "loads").
    const NAME: &'static str;
    /// The records of one data entry, if it is of this kind, with their step.
    fn of_entry(entry: &Entry) -> Option<(u64, &[Self])>;
}

impl Recorded for ParticleKinematics {
    const NAME: &'static str = "kinematics";
    fn of_entry(entry: &Entry) -> Option<(u64, &[Self])> {
        match entry {
            Entry::Kinematics { header, records } => Some((header.step, records)),
            _ => None,
        }
    }
}

impl Recorded for ParticleLoad {
    const NAME: &'static str = "loads";
    fn of_entry(entry: &Entry) -> Option<(u64, &[Self])> {
        match entry {
            Entry::Loads { header, records } => Some((header.step, records)),
            _ => None,
        }
    }
}

/// Every recorded slice of one kind by its step, read once (the newest wins, as a
/// subscriber keeps the newest sample).
fn by_step<T: Recorded>(trace: &Trace) -> HashMap<u64, &[T]> {
    trace.entries.iter().filter_map(T::of_entry).collect()
}

/// The first field where two values differ (paths like `force[1]`), with both values.
fn first_difference(path: &str, a: &Value, b: &Value) -> Option<(String, String, String)> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x.iter().find_map(|(k, va)| {
            let vb = y.get(k).unwrap_or(&Value::Null);
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            first_difference(&p, va, vb)
        }),
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (va, vb))| first_difference(&format!("{path}[{i}]"), va, vb)),
        // serde_json keeps an f64 exactly: equal values are equal bits (NaN is null on both).
        _ if a == b => None,
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            let d = y - x;
            Some((
                path.to_owned(),
                a.to_string(),
                format!(
                    "{b} (difference {d:.3e}, relative {:.3e})",
                    d / x.abs().max(f64::MIN_POSITIVE)
                ),
            ))
        }
        _ => Some((path.to_owned(), a.to_string(), b.to_string())),
    }
}

fn compare<T: Serialize>(recorded: &T, replayed: &T) -> Option<(String, String, String)> {
    let a = serde_json::to_value(recorded).unwrap_or(Value::Null);
    let b = serde_json::to_value(replayed).unwrap_or(Value::Null);
    first_difference("", &a, &b)
}

/// How a replay ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Every step matched; the text says how much was compared.
    Match(String),
    /// The first difference, in words.
    Diverged(String),
}

/// Replays `solver` (the `side` of the run) against `trace`, writing its output into the
/// folder `out`. `Err` means the replay could not be run (a broken trace, a solver error).
pub fn replay<X>(trace: &Trace, side: Side, solver: &mut X, out: &Path) -> Result<Outcome, String>
where
    X: SolverSide,
    X::In: Recorded,
    X::Out: Recorded,
{
    std::fs::create_dir_all(out)
        .map_err(|e| format!("cannot create the replay folder {}: {e}", out.display()))?;
    let config = out.join("config.toml");
    std::fs::write(&config, &trace.header.config_toml)
        .map_err(|e| format!("cannot write {}: {e}", config.display()))?;
    let name = match side {
        Side::Dem => "dem",
        Side::Fluid => "fluid",
    };
    // The trace read once into maps: a replay then costs one lookup per step, not a scan.
    let inputs = by_step::<X::In>(trace);
    let outputs = by_step::<X::Out>(trace);
    let mut done: HashMap<u64, Status> = HashMap::new();
    for e in &trace.entries {
        if let Entry::Status { from, status } = e
            && *from == side
            && status.kind == crate::messages::StatusKind::StepDone as u32
        {
            done.entry(status.step).or_insert(**status);
        }
    }
    let mut steps = 0u64;
    let mut records = 0usize;
    let commands = trace.entries.iter().filter_map(|e| match e {
        Entry::Command { to, command } if *to == side => Some(**command),
        _ => None,
    });
    for command in commands {
        let kind = CommandKind::from_u32(command.kind)
            .ok_or_else(|| format!("the trace holds an unknown command kind {}", command.kind))?;
        match kind {
            CommandKind::Hello => {
                let scene = Scene {
                    config_path: Text::new(&config.display().to_string()),
                    out_dir: Text::new(&out.display().to_string()),
                    ..command.scene
                };
                let path = command.path.as_str();
                let resume = (!path.is_empty()).then(|| Resume {
                    dir: path.into(),
                    step: command.step,
                    time: command.time,
                });
                solver.hello(&scene, resume.as_ref())?;
            }
            CommandKind::Advance => {
                let want = done.get(&command.step).copied();
                let input = inputs.get(&command.input_step).copied();
                let (Some(want), Some(input)) = (want, input) else {
                    // A trace cut short by a crash ends inside its last step.
                    if trace.truncated {
                        break;
                    }
                    return Err(format!(
                        "the trace lacks the {name} status of step {} or the partner's {} of step {}",
                        command.step,
                        X::In::NAME,
                        command.input_step
                    ));
                };
                let (diagnostics, _) = solver.advance(&command, input)?;
                if let Some((field, a, b)) = compare(&want.diagnostics, &diagnostics) {
                    return Ok(Outcome::Diverged(format!(
                        "step {}: {name} diagnostics.{field}: recorded {a}, replayed {b}",
                        command.step
                    )));
                }
                if let Some(recorded) = outputs.get(&command.step).copied() {
                    if recorded.len() != solver.output_count() {
                        return Ok(Outcome::Diverged(format!(
                            "step {}: {} recorded records, {} replayed",
                            command.step,
                            recorded.len(),
                            solver.output_count()
                        )));
                    }
                    for (i, r) in recorded.iter().enumerate() {
                        if let Some((field, a, b)) = compare(r, &solver.output(i)) {
                            return Ok(Outcome::Diverged(format!(
                                "step {}: {name} {} of particle {i}, {field}: recorded {a}, replayed {b}",
                                command.step,
                                X::Out::NAME
                            )));
                        }
                    }
                    records += recorded.len();
                }
                if command.snapshot != 0 {
                    solver.snapshot(command.step, command.time)?;
                }
                steps += 1;
            }
            CommandKind::Stop => {
                solver.finish(command.step, command.time)?;
            }
            CommandKind::Connect | CommandKind::Checkpoint => {}
        }
    }
    if steps == 0 {
        return Err(format!("the trace holds no step of the {name} solver"));
    }
    Ok(Outcome::Match(format!(
        "{name}: replayed {steps} steps; every diagnostic and all {records} published records are bitwise the recorded ones{}",
        if trace.truncated {
            " (the trace ends early: the run was cut short while recording)"
        } else {
            ""
        }
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_first_difference_is_named_by_its_path() {
        let a = json!({"id": 3, "force": [1.0, 2.0, 3.0], "torque": [0.0, 0.0, 0.0]});
        let b = json!({"id": 3, "force": [1.0, 2.5, 3.0], "torque": [0.0, 0.0, 1.0]});
        assert_eq!(
            first_difference("", &a, &b),
            Some((
                "force[1]".into(),
                "2.0".into(),
                "2.5 (difference 5.000e-1, relative 2.500e-1)".into()
            ))
        );
        assert_eq!(first_difference("", &a, &a), None);
        // Bits, not tolerance: the next f64 differs.
        let x = 0.1f64;
        let y = f64::from_bits(x.to_bits() + 1);
        assert!(compare(&x, &y).is_some());
    }
}
