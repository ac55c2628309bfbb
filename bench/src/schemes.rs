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
            reference: "the serial scheme",
        });
        rows.push(Row {
            case: "scheme",
            setting: setting("parallel", r),
            wall_s: parallel.wall,
            error: parallel.eta / serial.eta - 1.0,
            reference: "the serial scheme",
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
