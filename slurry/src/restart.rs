//! Checkpoints of a run as the coupler writes them, and `slurry run --resume DIR`.
//!
//! The coupler's own state is the record of the time series so far (the solvers keep
//! theirs, [`slurry_protocol::serve::SolverSide::checkpoint`]), the wall-clock seconds spent, and
//! the resolved config the run was started with, so a resume can refuse a changed config.

use std::path::{Path, PathBuf};

use crate::driver::{Checkpoints, Record};
use slurry_kit::checkpoint::{self, CheckpointError, StateReader, StateWriter};
use slurry_protocol::messages::COORDINATION_BINS;

/// The names of the record's time series in `coupler.h5`, with their data.
fn series(r: &Record) -> [(&'static str, &Vec<f64>); 11] {
    [
        ("time", &r.time),
        ("wall_shear_stress", &r.wall_shear_stress),
        ("wall_contact_stress", &r.wall_contact_stress),
        ("relative_viscosity", &r.relative_viscosity),
        ("kinetic_energy_fluid", &r.kinetic_energy_fluid),
        ("kinetic_energy_particles", &r.kinetic_energy_particles),
        ("mean_coordination_number", &r.mean_coordination_number),
        ("max_divergence", &r.max_divergence),
        ("particle_stress_xy", &r.particle_stress_xy),
        ("interparticle_stress_xy", &r.interparticle_stress_xy),
        ("apparent_solid_fraction", &r.apparent_solid_fraction),
    ]
}

fn save_record(w: &StateWriter, r: &Record) -> Result<(), CheckpointError> {
    for (name, data) in series(r) {
        w.f64s(name, data)?;
    }
    w.count_rows("coordination_histogram", &r.coordination_histogram)?;
    w.f64s("compute_s", &r.compute_s)?;
    w.f64s("wait_data_s", &r.wait_data_s)?;
    w.rows("stages", &r.stages)?;
    w.u64("steps_done", r.steps_done)
}

fn load_record(rd: &StateReader) -> Result<Record, CheckpointError> {
    let mut r = Record::default();
    let names: Vec<&str> = series(&r).iter().map(|(n, _)| *n).collect();
    let mut loaded = Vec::new();
    for name in &names {
        loaded.push(rd.f64s_any(name)?);
    }
    let len = loaded[0].len();
    if let Some(i) = loaded.iter().position(|s| s.len() != len) {
        return Err(CheckpointError(format!(
            "coupler.h5: the series '{}' has {} samples, 'time' has {len}",
            names[i],
            loaded[i].len()
        )));
    }
    let mut it = loaded.into_iter();
    let mut next = || it.next().unwrap_or_default();
    r.time = next();
    r.wall_shear_stress = next();
    r.wall_contact_stress = next();
    r.relative_viscosity = next();
    r.kinetic_energy_fluid = next();
    r.kinetic_energy_particles = next();
    r.mean_coordination_number = next();
    r.max_divergence = next();
    r.particle_stress_xy = next();
    r.interparticle_stress_xy = next();
    r.apparent_solid_fraction = next();
    r.coordination_histogram = rd.count_rows::<COORDINATION_BINS>("coordination_histogram")?;
    if r.coordination_histogram.len() != len {
        return Err(CheckpointError(
            "coupler.h5: the coordination histogram and the time series differ in length".into(),
        ));
    }
    let two = |v: Vec<f64>| [v[0], v[1]];
    r.compute_s = two(rd.f64s("compute_s", 2)?);
    r.wait_data_s = two(rd.f64s("wait_data_s", 2)?);
    let stages = rd.rows::<6>("stages", Some(2))?;
    r.stages = [stages[0], stages[1]];
    r.steps_done = rd.u64("steps_done")?;
    Ok(r)
}

/// The checkpoints of one run folder, as the time loop writes them.
pub struct RunCheckpoints {
    out: PathBuf,
    config_toml: String,
    /// Wall-clock seconds of the earlier sessions of this run.
    wall_before: f64,
    started: std::time::Instant,
    /// The step of the last committed checkpoint.
    pub last: Option<u64>,
}

impl RunCheckpoints {
    /// For run folder `out` started (or resumed, with `last` and the earlier sessions'
    /// `wall_before` seconds) with `config_toml`.
    pub fn new(out: &Path, config_toml: &str, last: Option<u64>, wall_before: f64) -> Self {
        Self {
            out: out.to_owned(),
            config_toml: config_toml.to_owned(),
            wall_before,
            started: std::time::Instant::now(),
            last,
        }
    }

    /// Wall-clock seconds of all sessions of this run so far.
    pub fn wall_s(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }
}

impl Checkpoints for RunCheckpoints {
    fn prepare(&mut self, step: u64) -> Result<PathBuf, String> {
        let dir = checkpoint::prepare(&self.out, step)?;
        // The solvers may run elsewhere in the file system's view (a thread or a process
        // started in another folder): give them an absolute path.
        Ok(std::fs::canonicalize(&dir).unwrap_or(dir))
    }

    fn commit(&mut self, step: u64, record: &Record) -> Result<(), String> {
        let dir = checkpoint::step_dir(&self.out, step);
        let w = StateWriter::create(&dir, "coupler", step)?;
        save_record(&w, record)?;
        w.text("config", &self.config_toml)?;
        w.f64("wall_time_s", self.wall_s())?;
        w.commit()?;
        checkpoint::commit(&self.out, step)?;
        self.last = Some(step);
        Ok(())
    }
}

/// What a resumed run starts from.
pub struct Resumed {
    /// The checkpoint's step.
    pub step: u64,
    /// Its folder (absolute).
    pub dir: PathBuf,
    /// The record up to that step.
    pub record: Record,
    /// Wall-clock seconds of the sessions before.
    pub wall_before: f64,
}

/// Loads the latest checkpoint of run folder `out`, whose resolved config is `config_toml`
/// (the text of `out/config.toml`). The error says what is missing or different.
pub fn load(out: &Path, config_toml: &str) -> Result<Resumed, String> {
    let (step, dir) = checkpoint::latest(out)?.ok_or_else(|| {
        format!(
            "{} has no checkpoint to resume from ({} is missing): the run stopped before its \
             first checkpoint; output.checkpoint_every sets how often they are written",
            out.display(),
            checkpoint::root(out).join("latest").display()
        )
    })?;
    let rd = StateReader::open(&dir, "coupler", step)?;
    let saved = rd.text("config")?;
    if saved != config_toml {
        return Err(format!(
            "{}/config.toml differs from the config the run was started with (saved in {}): \
             a resumed run continues the same run; start a new run for a changed config",
            out.display(),
            dir.join("coupler.h5").display()
        ));
    }
    let record = load_record(&rd)?;
    if record.steps_done != step {
        return Err(format!(
            "{}: the record is of step {}, the checkpoint of step {step}",
            dir.join("coupler.h5").display(),
            record.steps_done
        ));
    }
    Ok(Resumed {
        step,
        dir: std::fs::canonicalize(&dir).unwrap_or(dir),
        record,
        wall_before: rd.f64("wall_time_s")?,
    })
}
