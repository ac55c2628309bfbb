//! `summary.json` (DESIGN.md §4, a contract) and the coupler's part of `run.h5`.

use std::path::Path;

use coupler::config::Config;
use coupler::driver::Record;
use coupler::output::H5Writer;
use coupler::plan::Plan;
use coupler::rheology::{blocked_mean, viscosity};
use coupler::{LinkError, RunId};
use serde_json::{Value, json};

/// The result of a run, as written to `summary.json`.
pub struct Summary {
    json: Value,
}

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// Known limits of the physics that apply to this run (docs/validation.md).
fn caveats(config: &Config, plan: &Plan) -> Vec<String> {
    let mut c = Vec::new();
    let d_over_dx = config.particles.diameter / plan.dx;
    if plan.particle_count > 0 && d_over_dx < 6.0 {
        c.push(format!(
            "particles are {d_over_dx:.1} cells across: below d/h = 6 the IBM drag error exceeds a few percent (docs/validation.md)"
        ));
    }
    c
}

impl Summary {
    /// Builds the summary of a finished (or failed) run.
    pub fn new(
        config: &Config,
        plan: &Plan,
        record: &Record,
        wall_time_s: f64,
        error: Option<&LinkError>,
        run: &RunId,
        transport: &str,
    ) -> Self {
        let rate = config.shear.rate;
        let mu = config.fluid.viscosity;
        let v = viscosity(
            &record.time,
            &record.wall_shear_stress,
            plan.average_from,
            rate,
            mu,
        );
        let window: Vec<f64> = record
            .time
            .iter()
            .zip(&record.mean_coordination_number)
            .filter(|(t, _)| **t >= plan.average_from)
            .map(|(_, c)| *c)
            .collect();
        let coordination = blocked_mean(&window).mean;
        // The cross-check: η_r = 1 + <Σ^p_xy> / (μ γ̇) from the stresslets.
        let stresslet = viscosity(
            &record.time,
            &record.particle_stress_xy,
            plan.average_from,
            rate,
            mu,
        );
        let volume: f64 = config.domain.size.iter().product();
        let phi = plan.particle_count as f64 * std::f64::consts::PI / 6.0
            * config.particles.diameter.powi(3)
            / volume;
        let status = match error {
            None => "ok".to_owned(),
            Some(e) => e.to_string(),
        };
        let config_json = serde_json::to_value(config).unwrap_or(Value::Null);
        let json = json!({
            "status": status,
            "relative_viscosity": num(v.map_or(f64::NAN, |v| v.relative)),
            "relative_viscosity_stderr": num(v.map_or(f64::NAN, |v| v.relative_stderr)),
            "apparent_viscosity": num(v.map_or(f64::NAN, |v| v.apparent)),
            "mean_shear_rate": num(rate),
            "volume_fraction": num(phi),
            "particle_count": plan.particle_count,
            "wall_time_s": num(wall_time_s),
            "fluid_steps": record.steps_done,
            "particle_steps": record.steps_done * plan.subcycles,
            "mean_coordination_number": num(coordination),
            "relative_viscosity_stresslet": num(stresslet.map_or(f64::NAN, |v| 1.0 + v.relative)),
            "relative_viscosity_stresslet_stderr": num(stresslet.map_or(f64::NAN, |v| v.relative_stderr)),
            "averaging": {
                "window_start_s": num(plan.average_from),
                "window_start_strain": num(config.time.average_from_strain),
                "samples": v.map_or(0, |v| v.samples),
                "method": "time average of the mean wall shear stress of both walls from window_start; standard error by blocking (Flyvbjerg & Petersen 1989)",
            },
            "run_id": run.as_str(),
            "transport": transport,
            "dt_particle_s": num(plan.dt_particle),
            "dt_fluid_s": num(plan.dt_fluid),
            "subcycles": plan.subcycles,
            "timings_s": {
                "fluid_compute": num(record.compute_s[0]),
                "fluid_wait_data": num(record.wait_data_s[0]),
                "dem_compute": num(record.compute_s[1]),
                "dem_wait_data": num(record.wait_data_s[1]),
                "fluid_stages": record.stages[0].iter().map(|v| num(*v)).collect::<Vec<_>>(),
                "dem_stages": record.stages[1].iter().map(|v| num(*v)).collect::<Vec<_>>(),
            },
            "physics": {
                "fluid": "staggered-grid DNS (crate fluid)",
                "particles": "DEM with contacts and DLVO (crate dem)",
                "particle_fluid_coupling": if plan.particle_count > 0 {
                    "Kajishima (2001) body-force immersed boundary method (fluid/src/kajishima2001_ibm.rs)"
                } else {
                    "none (no particles)"
                },
                "viscous_diffusion_number": num(config.fluid.viscosity / config.fluid.density * plan.dt_fluid / (plan.dx * plan.dx)),
                "caveats": caveats(config, plan),
            },
            "config": config_json,
        });
        Self { json }
    }

    /// One line for the terminal.
    pub fn one_line(&self) -> String {
        let j = &self.json;
        let f = |k: &str| j[k].as_f64().unwrap_or(f64::NAN);
        format!(
            "slurry: done: relative viscosity {:.6} ± {:.1e} (φ = {:.4}, {} particles, {} fluid steps, {:.1} s wall)",
            f("relative_viscosity"),
            f("relative_viscosity_stderr"),
            f("volume_fraction"),
            j["particle_count"],
            j["fluid_steps"],
            f("wall_time_s")
        )
    }

    /// Writes `summary.json` and the coupler's `run.h5` into `out`.
    pub fn write(&self, out: &Path, config: &Config, record: &Record) -> Result<(), String> {
        let text = serde_json::to_string_pretty(&self.json).map_err(|e| e.to_string())?;
        let path = out.join("summary.json");
        let tmp = out.join("summary.json.tmp");
        std::fs::write(&tmp, text + "\n")
            .and_then(|()| std::fs::rename(&tmp, &path))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        self.write_h5(out, config, record)
            .map_err(|e| e.to_string())?;
        // After a failed run a killed solver's file may be unreadable: the
        // index is then skipped (the error is in summary.json already).
        match coupler::xdmf::write_xdmf(out, "particles.h5", "fields.h5") {
            Err(e) if self.json["status"] == "ok" => Err(e.to_string()),
            _ => Ok(()),
        }
    }

    fn write_h5(
        &self,
        out: &Path,
        config: &Config,
        record: &Record,
    ) -> Result<(), coupler::output::OutputError> {
        let h5 = H5Writer::create(&out.join("run.h5"))?;
        h5.write_config(&config.to_toml())?;
        h5.write_provenance("slurry")?;
        h5.write_timeseries(&[
            ("time", &record.time),
            ("wall_shear_stress", &record.wall_shear_stress),
            ("relative_viscosity", &record.relative_viscosity),
            ("kinetic_energy_fluid", &record.kinetic_energy_fluid),
            ("kinetic_energy_particles", &record.kinetic_energy_particles),
            ("mean_coordination_number", &record.mean_coordination_number),
            ("max_divergence", &record.max_divergence),
            ("particle_stress_xy", &record.particle_stress_xy),
        ])?;
        for (group, file) in [("particles", "particles.h5"), ("fields", "fields.h5")] {
            if out.join(file).exists() {
                h5.link_external(group, file)?;
            }
        }
        h5.close()
    }
}
