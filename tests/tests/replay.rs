//! Record and replay: `slurry run --record` writes every message of the run;
//! `fluid --replay` and `dem --replay` then run one side alone, fed the other side's
//! recorded data, and must reproduce the recording bitwise, or name the first step and
//! quantity that differ.

use std::path::Path;

use slurry_protocol::trace::{self, Entry};
use slurry_tests::*;

/// The recording shows the coupler's order: both Advances of step k + 1 go out before the
/// answers of step k are in, except after a step that is checkpointed, and the last.
fn assert_advances_go_out_ahead(entries: &[Entry], steps: u64) {
    use slurry_protocol::messages::{CommandKind, StatusKind};
    use slurry_protocol::trace::Side;
    let position = |want: &dyn Fn(&Entry) -> bool| entries.iter().position(want);
    for side in [Side::Fluid, Side::Dem] {
        for k in 1..steps {
            let advance = |kind: CommandKind, step: u64| {
                move |e: &Entry| {
                    matches!(e, Entry::Command { to, command }
                        if *to == side && command.kind == kind as u32 && command.step == step)
                }
            };
            let done = position(&|e: &Entry| {
                matches!(e, Entry::Status { from, status }
                    if *from == side && status.kind == StatusKind::StepDone as u32 && status.step == k)
            })
            .unwrap_or_else(|| panic!("{side:?}: no StepDone({k}) recorded"));
            let next = position(&advance(CommandKind::Advance, k + 1))
                .unwrap_or_else(|| panic!("{side:?}: no Advance({}) recorded", k + 1));
            let checkpointed = position(&advance(CommandKind::Checkpoint, k)).is_some();
            assert!(
                (next < done) != checkpointed,
                "{side:?}, step {k}: Advance({}) at entry {next}, StepDone({k}) at {done}, checkpoint {checkpointed}",
                k + 1
            );
        }
    }
}

fn replay(program: &str, trace: &Path, out: &Path) -> (Option<i32>, String) {
    let o = self::program(
        program,
        &[
            "--replay",
            trace.to_str().unwrap(),
            "--replay-out",
            out.to_str().unwrap(),
        ],
    );
    let text =
        String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.code(), text)
}

#[test]
fn each_solver_replays_the_recording_bitwise_and_names_the_first_difference() {
    let dir = scratch("replay");
    // A checkpoint every 10 steps: the recording then also shows the steps the coupler
    // does not send ahead of.
    let config = tiny_config(&dir, 0.03, "checkpoint_every = 10\n");
    let out = dir.join("out");
    let o = slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--record",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let path = out.join("trace.bin");
    let t = trace::read(&path).expect("a readable trace");
    assert!(!t.truncated);
    let steps = summary(&out)["fluid_steps"].as_u64().unwrap();
    assert_advances_go_out_ahead(&t.entries, steps);
    for program in ["fluid", "dem"] {
        let (code, text) = replay(program, &path, &dir.join(format!("replay-{program}")));
        assert_eq!(code, Some(0), "{text}");
        assert!(
            text.contains(&format!("replayed {steps} steps")) && text.contains("bitwise"),
            "{text}"
        );
    }
    // Tamper with the fluid's load on particle 2 at step 10: the fluid's replay no longer
    // matches its recorded output there; the particles, fed that load, move differently.
    let mut bad = t.clone();
    for e in &mut bad.entries {
        if let Entry::Loads { header, records } = e
            && header.step == 10
        {
            records[2].force[0] *= 1.001;
        }
    }
    let tampered = dir.join("tampered.bin");
    trace::write(&tampered, &bad).unwrap();
    let (code, text) = replay("fluid", &tampered, &dir.join("replay-fluid-bad"));
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("step 10: fluid loads of particle 2, force[0]"),
        "{text}"
    );
    let (code, text) = replay("dem", &tampered, &dir.join("replay-dem-bad"));
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("step 10: dem"), "{text}");
    // A trace cut short (a crash while recording) replays up to where it ends.
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("cut.bin");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (code, text) = replay("fluid", &cut, &dir.join("replay-cut"));
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("ends early"), "{text}");
    // Not a trace: exit 2 with the reason.
    let (code, text) = replay("dem", &config, &dir.join("replay-none"));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("not a slurry trace"), "{text}");
}
