//! The solver side of the step sequence, shared by `dem` and `fluid`:
//! answer the coupler's commands, read the partner's data, publish our own.

use std::fmt::Debug;
use std::path::{Path, PathBuf};
use std::time::Instant;

use iceoryx2::prelude::{Service, ZeroCopySend};

use crate::error::LinkError;
use crate::link::SolverLink;
use crate::messages::*;

/// What a solver program implements to take part in a coupled run.
pub trait SolverSide {
    /// Records it reads from its partner.
    type In: Debug + ZeroCopySend + Copy + 'static;
    /// Records it publishes.
    type Out: Debug + ZeroCopySend + Copy + 'static;

    /// Sets up from the handshake scene (and the config file it names); with `resume`,
    /// restores the state of that checkpoint instead of the initial state, and keeps the
    /// output files, without their snapshots after the checkpoint's step.
    fn hello(&mut self, scene: &Scene, resume: Option<&Resume>) -> Result<(), String>;
    /// Names of the stages whose times [`Self::advance`] returns, in that order (sent with
    /// `Ready`, so the coupler reports each time under its name). Default: none.
    fn stage_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// Number of records published per message.
    fn output_count(&self) -> usize;
    /// Record `i` of the current output.
    fn output(&self, i: usize) -> Self::Out;
    /// Advances as `command` says with the partner's `input`; returns the
    /// step's diagnostics and per-stage times (s).
    fn advance(
        &mut self,
        command: &Command,
        input: &[Self::In],
    ) -> Result<(Diagnostics, StageTimes), String>;
    /// Whether this solver takes its partner's data early ([`Self::early_input`]).
    /// Default: no.
    fn wants_early_input(&self) -> bool {
        false
    }
    /// The partner's data of the step after the one in use, as soon as it has arrived
    /// (while this solver waits for its next command, or from [`Self::advance_early`]):
    /// the work that needs this data alone may start (the fluid computes the next step's
    /// solid fraction from the particles' positions). The same data comes again as the
    /// `input` of the command that uses it. Default: nothing.
    fn early_input(&mut self, _header: &MessageHeader, _input: &[Self::In]) {}
    /// [`Self::advance`], with `early` to call between its stages: it hands the partner's
    /// data of the next step to its argument, once, if it has arrived (as
    /// [`Self::early_input`]). Default: [`Self::advance`].
    fn advance_early(
        &mut self,
        command: &Command,
        input: &[Self::In],
        early: &mut EarlyPoll<'_, Self::In>,
    ) -> Result<(Diagnostics, StageTimes), String> {
        let _ = early;
        self.advance(command, input)
    }
    /// Writes the state at the end of macro step `step` into the checkpoint folder `dir`
    /// (ours use `slurry_kit::checkpoint::StateWriter`): everything needed to continue bitwise
    /// as if never stopped.
    fn checkpoint(&mut self, dir: &Path, step: u64, time: f64) -> Result<(), String>;
    /// Writes an output snapshot of the current state.
    fn snapshot(&mut self, step: u64, time: f64) -> Result<(), String>;
    /// Writes the final output (called on Stop).
    fn finish(&mut self, step: u64, time: f64) -> Result<(), String>;
}

/// The poll of the partner's early data that [`SolverSide::advance_early`] may call: it
/// calls its argument with the data of the next step, once, if it has arrived.
pub type EarlyPoll<'a, In> = dyn FnMut(&mut dyn FnMut(&MessageHeader, &[In])) + 'a;

/// Where a resumed solver continues from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resume {
    /// The checkpoint folder.
    pub dir: PathBuf,
    /// The macro step at whose end the checkpoint was taken.
    pub step: u64,
    /// Simulated time at that step, s.
    pub time: f64,
}

fn status(kind: StatusKind, step: u64, time: f64) -> Status {
    Status {
        kind: kind as u32,
        protocol_version: PROTOCOL_VERSION,
        step,
        time,
        ..Status::default()
    }
}

/// Serves commands until Stop. A solver failure is reported to the coupler
/// as an `Error` status and returned.
pub fn serve<S: Service, X: SolverSide>(
    link: &mut SolverLink<S, X::In, X::Out>,
    solver: &mut X,
) -> Result<(), LinkError> {
    let mut step = 0;
    let mut time = 0.0;
    loop {
        let command = if solver.wants_early_input() {
            link.next_command_early(&mut |h, input| solver.early_input(h, input))?
        } else {
            link.next_command()?
        };
        let kind = CommandKind::from_u32(command.kind)
            .ok_or_else(|| LinkError::Protocol(format!("unknown command kind {}", command.kind)))?;
        let result: Result<Status, String> = match kind {
            CommandKind::Hello => (|| {
                if command.scene.run_id != link.run().value() {
                    return Err(format!(
                        "handshake for run {:x}, but this solver joined run {}",
                        command.scene.run_id,
                        link.run()
                    ));
                }
                let path = command.path.as_str();
                let resume = (!path.is_empty()).then(|| Resume {
                    dir: PathBuf::from(path),
                    step: command.step,
                    time: command.time,
                });
                solver.hello(&command.scene, resume.as_ref())?;
                if let Some(r) = &resume {
                    (step, time) = (r.step, r.time);
                }
                link.prepare_output(solver.output_count())
                    .map_err(|e| e.to_string())?;
                link.publish(step, time, solver.output_count(), |i| solver.output(i))
                    .map_err(|e| e.to_string())?;
                let mut ready = status(StatusKind::Ready, step, time);
                ready.text = stage_names_text(solver.stage_names());
                Ok(ready)
            })(),
            CommandKind::Advance => {
                let t_wait = Instant::now();
                // The coupler sends each Advance ahead: a Stop may come instead of the
                // data (the partner failed), and is served next.
                if !link.wait_input_or_stop(command.input_step)? {
                    continue;
                }
                let advanced = {
                    let (header, input, mut early) = link.input_and_early(command.input_step)?;
                    let wait = t_wait.elapsed().as_secs_f64();
                    if header.step != command.input_step {
                        return Err(LinkError::Protocol(format!(
                            "step {} needs the partner's data of step {}, the newest is of step {}",
                            command.step, command.input_step, header.step
                        )));
                    }
                    let t0 = Instant::now();
                    // A receive error of the early data shows again in the next `input`.
                    let mut poll = |f: &mut dyn FnMut(&MessageHeader, &[X::In])| {
                        let _ = early.poll(f);
                    };
                    solver
                        .advance_early(&command, input, &mut poll)
                        .map(|(d, stages)| (d, stages, wait, t0.elapsed().as_secs_f64()))
                };
                advanced.and_then(|(diagnostics, stages, wait, compute)| {
                    step = command.step;
                    time = command.time;
                    link.publish(step, time, solver.output_count(), |i| solver.output(i))
                        .map_err(|e| e.to_string())?;
                    if command.snapshot != 0 {
                        solver.snapshot(step, time)?;
                    }
                    let mut s = status(StatusKind::StepDone, step, time);
                    s.diagnostics = diagnostics;
                    s.timings = Timings {
                        compute_s: compute,
                        wait_data_s: wait,
                        stages,
                    };
                    Ok(s)
                })
            }
            CommandKind::Connect => link
                .connect_input()
                .map(|_| status(StatusKind::Ready, step, time))
                .map_err(|e| e.to_string()),
            CommandKind::Checkpoint => {
                if command.step == step {
                    solver
                        .checkpoint(Path::new(command.path.as_str()), step, time)
                        .map(|()| status(StatusKind::CheckpointDone, step, time))
                } else {
                    Err(format!(
                        "a checkpoint of step {} was asked for, but this solver is at step {step}",
                        command.step
                    ))
                }
            }
            CommandKind::Stop => solver
                .finish(step, time)
                .map(|()| status(StatusKind::Stopped, step, time)),
        };
        match result {
            Ok(s) => {
                link.send_status(s)?;
                if kind == CommandKind::Stop {
                    return Ok(());
                }
            }
            Err(text) => {
                let mut s = status(StatusKind::Error, step, time);
                s.text = Text::new(&text);
                link.send_status(s)?;
                return Err(LinkError::Remote {
                    role: link.role().name().to_owned(),
                    text,
                });
            }
        }
    }
}
