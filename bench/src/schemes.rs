//! The serial against the parallel coupling scheme on the Fig. 6 water scene.

use std::path::Path;

use crate::*;

/// The serial and the parallel scheme on the Fig. 6 water scene (n = 227 sub-steps: the
/// particles are a third of the compute there): two rows and the target's line.
pub(crate) fn schemes(dir: &Path, quick: bool) -> (Vec<Row>, String) {
    let strain = if quick { "0.1" } else { "0.5" };
    let sets = |scheme: &str| {
        vec![
            format!("coupling.scheme=\"{scheme}\""),
            format!("time.duration_strain={strain}"),
            "time.average_from_strain=0.02".to_owned(),
        ]
    };
    let speed_up = |serial: &Coupled, parallel: &Coupled| serial.wall / parallel.wall;
    let rounds = rounds(quick);
    let run = |scheme: &str, r: usize| {
        coupled_scene(
            dir,
            "water.toml",
            &format!("scheme_{scheme}_{r}"),
            &sets(scheme),
        )
    };
    let pairs = match alternated(rounds, |r| run("serial", r), |r| run("parallel", r)) {
        Ok(pairs) => pairs,
        Err(e) => return (Vec::new(), format!("the scheme comparison failed: {e}")),
    };
    let setting = |scheme: &str, r: usize| {
        format!(
            "fig6_dispersed (82 particles, n = 227), strain {strain}, {scheme}, pair {}",
            r + 1
        )
    };
    let mut rows = Vec::new();
    for (r, (serial, parallel)) in pairs.iter().enumerate() {
        rows.push(Row {
            case: "scheme",
            setting: setting("serial", r),
            wall_s: serial.wall,
            error: 0.0,
            reference: "the serial scheme".into(),
        });
        rows.push(Row {
            case: "scheme",
            setting: setting("parallel", r),
            wall_s: parallel.wall,
            error: parallel.eta / serial.eta - 1.0,
            reference: "the serial scheme".into(),
        });
    }
    let (serial, parallel) = median_pair(&pairs, speed_up);
    // The bound of the cores: no run finishes before its CPU time spread over all of them.
    // The serial run already keeps more than one core busy (the fluid's threads), so a
    // scheme that does the same work gains at most cores x serial wall / its CPU time.
    let [f, d] = serial.compute;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let line = format!(
        "serial {:.2} s against parallel {:.2} s: {:.2}x (target >= 1.7; the median of {} pairs run back to back, in the order run: {}); eta_r {:.4} +- {:.1e} against {:.4} +- {:.1e}, {:.2} error bars apart; the particles take {:.0} % of the serial compute ({d:.2} s of {:.2} s); the serial run used {:.2} CPU-s ({:.2} cores busy), the parallel one {:.2} CPU-s, so on {cores} cores it cannot finish in less than {:.2} s: at most {:.2}x with that work (its spin-waits included)",
        serial.wall,
        parallel.wall,
        speed_up(serial, parallel),
        pairs.len(),
        ratios(&pairs, speed_up),
        serial.eta,
        serial.stderr,
        parallel.eta,
        parallel.stderr,
        (parallel.eta - serial.eta).abs() / serial.stderr.max(parallel.stderr),
        100.0 * d / (f + d),
        f + d,
        serial.cpu,
        serial.cpu / serial.wall,
        parallel.cpu,
        parallel.cpu / cores,
        serial.wall * cores / parallel.cpu,
    );
    (rows, line)
}

/// The scene of the aggregating comparison: Table 1's agglomerated slurry.
pub(crate) const AGGLOMERATED: &str = include_str!("../../configs/fig6_agglomerated.toml");

/// Sub-steps of the reference runs: a quarter of the automatic fluid step of the scene.
const REFERENCE_SUBCYCLES: u64 = 57;

/// Mean and standard error of the mean of `x` (NaN error for fewer than two).
fn mean_stderr(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The parallel scheme's lag correction is a drag response of this strength within the
/// fluid step (`coupling.lag_drag_factor`, its default); the serial scheme gets the same
/// response with `coupling.drag_response`, so that the two differ only by the lag.
const DRAG_RESPONSE: f64 = 5.0;

/// Both schemes on Table 1's agglomerated scene (`configs/fig6_agglomerated.toml`, Ma = 1,
/// 758 particles), `seeds` seeds to strain `strain`: the parallel scheme against the
/// serial one with the same drag response (what the lag alone costs), and both against
/// the serial scheme at a quarter of the fluid step (the step error), and the serial scheme
/// with the DLVO forces every few particle steps against every step. Single aggregating
/// trajectories diverge, so the comparison is by seed and over the seeds. Rows per run,
/// and the line of the paired differences with their standard errors.
pub(crate) fn aggregating_schemes(dir: &Path, seeds: u64, strain: f64) -> (Vec<Row>, String) {
    if let Err(e) = std::fs::write(dir.join("agglomerated.toml"), AGGLOMERATED) {
        return (Vec::new(), format!("cannot write the scene: {e}"));
    }
    let run = |label: &str, scheme: &str, extra: &[String], seed: u64| {
        let mut sets = vec![
            format!("coupling.scheme=\"{scheme}\""),
            format!("particles.seed={seed}"),
            format!("time.duration_strain={strain}"),
            "time.until_steady=false".to_owned(),
            format!("time.average_from_strain={}", 0.2 * strain),
            format!("output.snapshot_every_strain={strain}"),
        ];
        sets.extend_from_slice(extra);
        coupled_scene(
            dir,
            "agglomerated.toml",
            &format!("aggregating_{label}_{seed}"),
            &sets,
        )
    };
    let quarter = [format!("time.subcycles={REFERENCE_SUBCYCLES}")];
    let response = [format!("coupling.drag_response={DRAG_RESPONSE}")];
    let interval = ["dlvo.evaluate_every=\"auto\"".to_owned()];
    let mut rows = Vec::new();
    let (mut d_parallel, mut d_serial, mut d_lag, mut speed) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut d_interval, mut interval_speed) = (Vec::new(), Vec::new());
    for seed in 1..=seeds {
        // One run after another: a failed run ends the comparison before the next starts.
        let mut runs = Vec::with_capacity(5);
        for (label, scheme, extra) in [
            ("reference", "serial", &quarter[..]),
            ("serial", "serial", &[][..]),
            ("serial_response", "serial", &response[..]),
            ("parallel", "parallel", &[][..]),
            ("serial_dlvo_interval", "serial", &interval[..]),
        ] {
            match run(label, scheme, extra, seed) {
                Ok(c) => runs.push(c),
                Err(e) => return (rows, format!("the aggregating comparison failed: {e}")),
            }
        }
        let [reference, serial, responding, parallel, spaced]: [Coupled; 5] =
            runs.try_into().expect("five runs");
        let reference_name = "the serial scheme at a quarter of the fluid step, same seed";
        for (scheme, c) in [
            ("serial", &serial),
            ("serial with drag response 5", &responding),
            ("parallel", &parallel),
            (
                "serial, DLVO every few steps (dlvo.evaluate_every = auto)",
                &spaced,
            ),
        ] {
            rows.push(Row {
                case: "scheme_aggregating",
                setting: format!(
                    "Table 1 agglomerated (758 particles, Ma = 1), strain {strain}, {scheme}, seed {seed}"
                ),
                wall_s: c.wall,
                error: c.eta / reference.eta - 1.0,
                reference: reference_name.into(),
            });
        }
        d_serial.push(serial.eta / reference.eta - 1.0);
        d_parallel.push(parallel.eta / reference.eta - 1.0);
        d_lag.push(parallel.eta / responding.eta - 1.0);
        speed.push(serial.wall / parallel.wall);
        d_interval.push(spaced.eta / serial.eta - 1.0);
        interval_speed.push(serial.wall / spaced.wall);
    }
    let (p, pe) = mean_stderr(&d_parallel);
    let (s, se) = mean_stderr(&d_serial);
    let (l, le) = mean_stderr(&d_lag);
    let (v, _) = mean_stderr(&speed);
    let (k, ke) = mean_stderr(&d_interval);
    let (kv, _) = mean_stderr(&interval_speed);
    let line = format!(
        "Table 1's agglomerated scene (Ma = 1), {seeds} seeds, strain {strain}, paired by seed: the parallel scheme against the serial one with the same drag response (coupling.drag_response = {DRAG_RESPONSE}; the lag alone) {:+.2} +- {:.2} %; against the serial scheme at a quarter of the fluid step (n = {REFERENCE_SUBCYCLES}): parallel {:+.2} +- {:.2} %, serial {:+.2} +- {:.2} % (the automatic step, n = 227); the parallel run {v:.2}x as fast as the serial one; the DLVO forces every few particle steps (dlvo.evaluate_every = \"auto\") against every step, serial: {:+.3} +- {:.3} %, {kv:.2}x as fast",
        100.0 * l,
        100.0 * le,
        100.0 * p,
        100.0 * pe,
        100.0 * s,
        100.0 * se,
        100.0 * k,
        100.0 * ke,
    );
    (rows, line)
}
