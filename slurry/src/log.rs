//! `DIR/slurry.log`: what the terminal showed during a run, plus the thermo table (a
//! line every so often with the run's instantaneous state, in the manner of LAMMPS's
//! thermo output). Lines before the output folder is prepared go to the terminal only (a
//! refused run leaves the folder untouched).

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

/// The log of the run in progress (None between runs).
static LOG: Mutex<Option<File>> = Mutex::new(None);

/// Opens `DIR/slurry.log`: new for a run, appended to when resuming.
pub(crate) fn open(out: &Path, append: bool) -> Result<(), String> {
    let path = out.join("slurry.log");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .append(append)
        .truncate(!append)
        .open(&path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    *LOG.lock().unwrap_or_else(|e| e.into_inner()) = Some(file);
    Ok(())
}

/// Closes the log (the end of a run).
pub(crate) fn close() {
    if let Some(mut f) = LOG.lock().unwrap_or_else(|e| e.into_inner()).take() {
        let _ = f.flush();
    }
}

/// Writes `line` to the log only.
pub(crate) fn file(line: &str) {
    if let Some(f) = LOG.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
        // A full disk must not stop the run: the results go to their own files.
        let _ = writeln!(f, "{line}");
    }
}

/// Writes `line` to the terminal (stderr) and to the log.
pub(crate) fn both(line: &str) {
    eprintln!("{line}");
    file(line);
}

/// `eprintln!` that also writes the line to the run's log.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::log::both(&format!($($arg)*))
    };
}
pub(crate) use say;

/// The thermo table's columns (units in the header).
pub(crate) const THERMO_HEADER: &str = "thermo      step     strain       time_s  wall_stress_Pa      eta_r     KE_fluid_J  KE_particles_J    max_div_1/s       Z";

/// Thermo lines per run: one every `macro_steps / THERMO_LINES` fluid steps, on a step
/// that records a sample.
pub(crate) const THERMO_LINES: u64 = 50;

/// The thermo interval of a run, fluid steps: a multiple of the sampling interval giving
/// about [`THERMO_LINES`] lines.
pub(crate) fn thermo_every(macro_steps: u64, sample_every: u64) -> u64 {
    let sample = sample_every.max(1);
    let want = (macro_steps / THERMO_LINES).max(1);
    want.div_ceil(sample) * sample
}

/// One thermo line of the latest sample of `record` at fluid step `step`.
pub(crate) fn thermo_line(step: u64, shear_rate: f64, record: &crate::driver::Record) -> String {
    let last = |x: &[f64]| x.last().copied().unwrap_or(f64::NAN);
    let t = last(&record.time);
    format!(
        "thermo {step:>10} {:>10.4} {:>12.5e} {:>15.6e} {:>10.5} {:>14.5e} {:>15.5e} {:>14.3e} {:>7.3}",
        t * shear_rate,
        t,
        last(&record.wall_shear_stress),
        last(&record.relative_viscosity),
        last(&record.kinetic_energy_fluid),
        last(&record.kinetic_energy_particles),
        last(&record.max_divergence),
        last(&record.mean_coordination_number),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thermo_interval_is_a_multiple_of_the_sampling() {
        assert_eq!(thermo_every(1000, 1), 20);
        assert_eq!(thermo_every(1000, 3), 21);
        assert_eq!(thermo_every(10, 5), 5);
        assert_eq!(thermo_every(0, 0), 1);
    }
}
