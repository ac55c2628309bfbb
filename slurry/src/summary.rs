//! `summary.json` (a contract: the README's Outputs) and the coupler's part of `run.h5`.

use std::path::Path;

use crate::driver::Record;
use crate::empirical;
use crate::rheology::{MSER_BATCH, mser_truncation, viscosity};
use serde_json::{Value, json};
use slurry_kit::output::H5Writer;
use slurry_protocol::messages::COORDINATION_BINS;
use slurry_protocol::{LinkError, RunId};
use slurry_scene::config::Config;
use slurry_scene::config::Startup;
use slurry_scene::plan::Plan;

/// Checkpoints and resumes of a run, for `summary.json`.
pub struct Restarts {
    /// `output.checkpoint_every`.
    pub every_steps: u64,
    /// Step of the latest checkpoint (None: none written).
    pub last_step: Option<u64>,
    /// The step this session resumed from (None: it started the run).
    pub resumed_from_step: Option<u64>,
    /// The command that continues the run.
    pub resume_command: String,
}

/// The result of a run, as written to `summary.json`.
pub struct Summary {
    json: Value,
}

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The caveats of this run: those its config predicts, and a drift only the run shows.
fn caveats(config: &Config, plan: &Plan, window: &Window) -> Vec<crate::caveats::Caveat> {
    let mut c = Vec::new();
    if window.drifting {
        c.push(crate::caveats::drifting());
    }
    c.extend(crate::caveats::predicted(config, plan));
    c
}

/// The averaging window of a run.
struct Window {
    /// Start, s.
    start: f64,
    /// The rule that set it, for `summary.json`.
    rule: &'static str,
    /// The MSER-5 cut sits at its search limit (half the batches): the wall stress drifts
    /// through the whole run, so no window is stationary.
    drifting: bool,
}

/// The averaging window: from the configured `time.average_from_strain`, or later where
/// the MSER-5 rule finds the wall-stress start-up transient lasting longer
/// (`rheology.startup = "mser"`).
fn window(config: &Config, plan: &Plan, record: &Record) -> Window {
    let configured = plan.average_from;
    if config.rheology.startup == Startup::Fixed {
        return Window {
            start: configured,
            rule: "fixed: time.average_from_strain",
            drifting: false,
        };
    }
    let series = &record.wall_shear_stress;
    let cut = mser_truncation(series);
    let batches = series.len() / MSER_BATCH;
    let drifting = batches >= 4 && cut == batches / 2 * MSER_BATCH;
    let (start, rule) = match record.time.get(cut) {
        Some(&t) if cut > 0 && t > configured => (
            t,
            if drifting {
                "mser: at its search limit (half the run): the wall stress still drifts, see physics.caveats"
            } else {
                "mser: the MSER-5 truncation of the wall-stress series (White 1997), later than time.average_from_strain"
            },
        ),
        _ => (
            configured,
            "mser: time.average_from_strain (the MSER-5 truncation of the wall-stress series is earlier)",
        ),
    };
    Window {
        start,
        rule,
        drifting,
    }
}

/// Whether a series is stationary by the run's own criterion: it holds at least four
/// MSER-5 batches and its MSER-5 start-up cut leaves more than half of it (a cut at the
/// search limit, half the series, means it still drifts).
fn stationary_series(series: &[f64]) -> bool {
    let batches = series.len() / MSER_BATCH;
    batches >= 4 && mser_truncation(series) < batches / 2 * MSER_BATCH
}

/// Whether the record so far is a steady state by the run's criterion
/// (`time.until_steady`): the wall stress and the coordination number both stationary
/// ([`stationary_series`]) and η_r's relative standard error over the averaging window
/// below `time.steady_stderr`.
pub fn steady(config: &Config, plan: &Plan, record: &Record) -> bool {
    let Some(checks) = plan.steady else {
        return false;
    };
    if !stationary_series(&record.wall_shear_stress)
        || !stationary_series(&record.mean_coordination_number)
    {
        return false;
    }
    let w = window(config, plan, record);
    let v = viscosity(
        &record.time,
        &record.wall_shear_stress,
        w.start,
        config.shear.rate,
        config.fluid.viscosity,
    );
    v.is_some_and(|v| v.relative_stderr < checks.stderr * v.relative)
}

/// Mean over the samples at or after `from` of the finite values of `x` (NaN if none).
fn window_mean(time: &[f64], x: &[f64], from: f64) -> f64 {
    let (sum, n) = time
        .iter()
        .zip(x)
        .filter(|(t, v)| **t >= from && v.is_finite())
        .fold((0.0, 0usize), |(s, n), (_, v)| (s + v, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// Fraction of the particles with each coordination number (k = 0 ..= 14, and >= 15),
/// averaged over the samples at or after `from`.
fn coordination_distribution(record: &Record, from: f64) -> Vec<f64> {
    let mut acc = [0u64; COORDINATION_BINS];
    for (t, h) in record.time.iter().zip(&record.coordination_histogram) {
        if *t >= from {
            for (a, c) in acc.iter_mut().zip(h) {
                *a += u64::from(*c);
            }
        }
    }
    let total: u64 = acc.iter().sum();
    acc.iter()
        .map(|&c| {
            if total > 0 {
                c as f64 / total as f64
            } else {
                0.0
            }
        })
        .collect()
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
        let window = window(config, plan, record);
        let (start, start_rule) = (window.start, window.rule);
        let v = viscosity(&record.time, &record.wall_shear_stress, start, rate, mu);
        let coordination = window_mean(&record.time, &record.mean_coordination_number, start);
        // The cross-check: η_r = 1 + <Σ^p_xy> / (μ γ̇) from the stresslets.
        let stresslet = viscosity(&record.time, &record.particle_stress_xy, start, rate, mu);
        let interparticle = viscosity(
            &record.time,
            &record.interparticle_stress_xy,
            start,
            rate,
            mu,
        );
        // The whole particle stress: hydrodynamic stresslets plus the interparticle forces.
        let total: Vec<f64> = record
            .particle_stress_xy
            .iter()
            .zip(&record.interparticle_stress_xy)
            .map(|(a, b)| a + b)
            .collect();
        let particle_stress = viscosity(&record.time, &total, start, rate, mu);
        let apparent_phi = window_mean(&record.time, &record.apparent_solid_fraction, start);
        let volume: f64 = config.domain.size.iter().product();
        let phi = plan.particle_count as f64 * std::f64::consts::PI / 6.0
            * config.particles.diameter.powi(3)
            / volume;
        let status = match error {
            None => "ok".to_owned(),
            Some(e) => e.to_string(),
        };
        let config_json = serde_json::to_value(config).unwrap_or(Value::Null);
        // The scene analysis, as the solvers obeyed it (once: the DLVO decision solves for
        // its cutoff).
        let decisions = slurry_scene::analysis::decisions(config, true);
        let caveats = caveats(config, plan, &window);
        let groups = slurry_scene::analysis::groups(config);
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
            "particle_steps": plan.particle_steps_through(record.steps_done),
            "mean_coordination_number": num(coordination),
            "stationary": stationary_series(&record.wall_shear_stress)
                && stationary_series(&record.mean_coordination_number),
            "steady_state": {
                "until_steady": config.time.until_steady,
                "found_at_strain": record.steady_at_step.map_or(Value::Null, |s| num(plan.time_at(s) * rate)),
                "ended_at_strain": num(plan.time_at(record.steps_done) * rate),
                "criterion": if config.time.until_steady {
                    format!(
                        "from strain {} on, every {} strain: the wall stress and the coordination number stationary (MSER-5 cut within the first half) and the relative standard error of eta_r below {}",
                        config.time.steady_min_strain, config.time.steady_check_every_strain, config.time.steady_stderr
                    )
                } else {
                    "time.until_steady = false: the run goes to its duration".to_owned()
                },
            },
            "mason_number": groups.mason.map_or(Value::Null, num),
            "bond_force_n": groups.bond_force.map_or(Value::Null, num),
            "stokes_number": num(groups.stokes),
            "reynolds_number": groups.reynolds.map_or(Value::Null, num),
            "relative_viscosity_stresslet": num(stresslet.map_or(f64::NAN, |v| 1.0 + v.relative)),
            "relative_viscosity_stresslet_stderr": num(stresslet.map_or(f64::NAN, |v| v.relative_stderr)),
            "relative_viscosity_interparticle": num(interparticle.map_or(f64::NAN, |v| v.relative)),
            "relative_viscosity_particle_stress": num(particle_stress.map_or(f64::NAN, |v| 1.0 + v.relative)),
            "relative_viscosity_particle_stress_stderr": num(particle_stress.map_or(f64::NAN, |v| v.relative_stderr)),
            "averaging": {
                "window_start_s": num(start),
                "window_start_strain": num(start * rate),
                "configured_start_strain": num(config.time.average_from_strain),
                "startup_rule": start_rule,
                "samples": v.map_or(0, |v| v.samples),
                "method": "time average of the mean wall shear stress of both walls from window_start; standard error by blocking (Flyvbjerg & Petersen 1989)",
            },
            "diameter_over_gap": num(if config.domain.y_boundary == slurry_scene::config::YBoundary::Walls {
                config.particles.diameter / config.domain.size[1]
            } else {
                f64::NAN
            }),
            "coordination_distribution": coordination_distribution(record, start),
            "coordination_gap_m": num(config.contact.coordination_gap),
            "apparent_solid_fraction": num(apparent_phi),
            "immobile_threshold": num(config.rheology.immobile_threshold),
            "empirical": {
                "einstein": num(empirical::einstein(phi)),
                "batchelor_green": num(empirical::batchelor_green(phi)),
                "mori_ototake_052": num(empirical::mori_ototake(phi, 0.52)),
                "mori_ototake_057": num(empirical::mori_ototake(phi, 0.57)),
                "krieger_dougherty_064": num(empirical::krieger_dougherty(phi, 0.64)),
                "eilers_064": num(empirical::eilers(phi, 0.64)),
                "mooney_135": num(empirical::mooney(phi, 1.35)),
                "thomas": num(empirical::thomas(phi)),
                "mori_ototake_057_at_apparent_solid_fraction": num(empirical::mori_ototake(apparent_phi, 0.57)),
            },
            "run_id": run.as_str(),
            "transport": transport,
            "dt_particle_s": num(plan.dt_particle),
            "dt_fluid_s": num(plan.dt_fluid),
            "subcycles": plan.subcycles,
            "placement_clearance_m": num(if config.particles.arrangement == slurry_scene::config::Arrangement::Random {
                plan.clearance
            } else {
                f64::NAN
            }),
            "timings_s": {
                "fluid_compute": num(record.compute_s[0]),
                "fluid_wait_data": num(record.wait_data_s[0]),
                "dem_compute": num(record.compute_s[1]),
                "dem_wait_data": num(record.wait_data_s[1]),
                "fluid_stages": record.stages[0].iter().map(|v| num(*v)).collect::<Vec<_>>(),
                "dem_stages": record.stages[1].iter().map(|v| num(*v)).collect::<Vec<_>>(),
                "stages": {
                    "fluid": Self::named_stages(record, 0).into_iter().map(|(n, t)| (n, num(t))).collect::<serde_json::Map<_, _>>(),
                    "dem": Self::named_stages(record, 1).into_iter().map(|(n, t)| (n, num(t))).collect::<serde_json::Map<_, _>>(),
                },
            },
            "physics": {
                "fluid": "staggered-grid DNS (crate fluid)",
                "particles": "DEM with contacts and DLVO (crate dem)",
                "particle_fluid_coupling": if plan.particle_count > 0 {
                    "Kajishima (2001) body-force immersed boundary method (fluid/src/kajishima2001_ibm.rs)"
                } else {
                    "none (no particles)"
                },
                "analysis": decisions
                    .iter()
                    .map(|d| json!({
                        "stage": d.stage,
                        "skipped": d.skipped,
                        "approximation": d.approximation,
                        "reason": d.reason,
                    }))
                    .collect::<Vec<_>>(),
                "coupling_scheme": crate::check::scheme_line(config),
                "viscous_diffusion_number": num(crate::caveats::viscous_diffusion_number(config, plan)),
                "caveats": caveats.iter().map(|c| c.text.as_str()).collect::<Vec<_>>(),
                "caveat_tags": caveats.iter().map(|c| c.tag.as_str()).collect::<Vec<_>>(),
            },
            "config": config_json,
        });
        Self { json }
    }

    /// Adds `physics.dlvo_evaluate_every`: the particle steps between DLVO evaluations the
    /// particle solver took (`dlvo.evaluate_every` with "auto" resolved; null where no DLVO
    /// force was evaluated).
    pub fn with_dlvo_interval(mut self, every: Option<u32>) -> Self {
        self.json["physics"]["dlvo_evaluate_every"] = every.map_or(Value::Null, Value::from);
        self
    }

    /// Adds the `checkpoint` object: the interval, the latest checkpoint, where this
    /// session resumed from, and (for a run that did not finish) the command that goes on.
    pub fn with_restarts(mut self, r: &Restarts) -> Self {
        let finished = self.json["status"] == "ok";
        self.json["checkpoint"] = json!({
            "every_steps": r.every_steps,
            "last_step": r.last_step,
            "resumed_from_step": r.resumed_from_step,
            "resume_command": if !finished && r.last_step.is_some() {
                Value::from(r.resume_command.as_str())
            } else {
                Value::Null
            },
        });
        self
    }

    /// With dynamic similarity (`requested.shear.similarity_factor` f > 1; the summary
    /// built from the scene the solvers ran, `Config::simulated`): reports at the requested
    /// rate. `mean_shear_rate` and the averaging window's start in seconds are the
    /// requested ones (η_r, η_app, Z and every strain are unchanged by the scaling); the
    /// Stokes and Reynolds numbers are the requested scene's; `config` is the config as
    /// given; and `similarity` records the factor, what was scaled and the simulated
    /// scene's numbers. Without similarity it changes nothing.
    pub fn reported_at(mut self, requested: &Config) -> Self {
        let f = requested.shear.similarity_factor;
        if f == 1.0 {
            return self;
        }
        let j = &mut self.json;
        let simulated_rate = j["mean_shear_rate"].as_f64().unwrap_or(f64::NAN);
        let (stokes, reynolds) = (j["stokes_number"].clone(), j["reynolds_number"].clone());
        j["mean_shear_rate"] = num(simulated_rate / f);
        if let Some(t) = j["averaging"]["window_start_s"].as_f64() {
            j["averaging"]["window_start_s"] = num(t * f);
        }
        let g = slurry_scene::analysis::groups(requested);
        j["stokes_number"] = num(g.stokes);
        j["reynolds_number"] = g.reynolds.map_or(Value::Null, num);
        j["similarity"] = json!({
            "factor": num(f),
            "simulated_shear_rate": num(simulated_rate),
            "scaled": format!("the shear rate and both DLVO forces x {f} (dlvo.force_scale); the Mason number and every force ratio kept; contact and rolling stiffnesses kept; durations in seconds / {f}"),
            "simulated_stokes_number": stokes,
            "simulated_reynolds_number": reynolds,
            "time_series": "run.h5's time, wall stresses, particle stresses, kinetic energies and divergence at the requested rate (time x factor, stresses / factor, energies / factor^2, divergence / factor); dt_particle_s, dt_fluid_s, the snapshots' times and the solvers' logs are the simulated scene's",
        });
        j["config"] = serde_json::to_value(requested).unwrap_or(Value::Null);
        self
    }

    /// One line for the terminal.
    pub fn one_line(&self) -> String {
        let j = &self.json;
        let f = |k: &str| j[k].as_f64().unwrap_or(f64::NAN);
        let tags = crate::caveats::tags_of(j);
        format!(
            "slurry: done: relative viscosity {:.6} ± {:.1e} (φ = {:.4}, {} particles, {} fluid steps, {:.1} s wall){}; caveats: {}",
            f("relative_viscosity"),
            f("relative_viscosity_stderr"),
            f("volume_fraction"),
            j["particle_count"],
            j["fluid_steps"],
            f("wall_time_s"),
            match (
                j["steady_state"]["until_steady"].as_bool(),
                j["steady_state"]["found_at_strain"].as_f64(),
            ) {
                (Some(true), Some(g)) => format!("; steady state at strain {g:.3}"),
                (Some(true), None) => format!(
                    "; NO steady state by the maximum strain {:.3}",
                    j["steady_state"]["ended_at_strain"]
                        .as_f64()
                        .unwrap_or(f64::NAN)
                ),
                _ => String::new(),
            },
            if tags == "none" {
                tags
            } else {
                format!("{tags} (summary.json physics.caveats)")
            }
        )
    }

    /// Writes `timeseries.png` (and `.svg`) into `out`: the instantaneous η_r and the
    /// coordination number against strain, the averaging window shaded (nothing without
    /// samples).
    pub fn write_timeseries_plot(&self, out: &Path, record: &Record) -> Result<(), String> {
        if record.time.is_empty() {
            return Ok(());
        }
        let j = &self.json;
        let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
        let rate = f(&j["mean_shear_rate"]);
        let strain: Vec<f64> = record.time.iter().map(|t| t * rate).collect();
        let status = j["status"].as_str().unwrap_or("?");
        crate::plot::timeseries_plot(
            &out.join("timeseries.png"),
            &crate::plot::TimeSeriesPlot {
                title: format!(
                    "run {}: φ = {:.3}, shear rate {:.1e} 1/s{}",
                    j["run_id"].as_str().unwrap_or("?"),
                    f(&j["volume_fraction"]),
                    rate,
                    if status == "ok" {
                        ""
                    } else {
                        " (did not finish)"
                    }
                ),
                strain: &strain,
                eta: &record.relative_viscosity,
                coordination: &record.mean_coordination_number,
                window_start: f(&j["averaging"]["window_start_strain"]),
                mean: f(&j["relative_viscosity"]),
                stderr: f(&j["relative_viscosity_stderr"]),
            },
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
        match slurry_kit::xdmf::write_xdmf(out, "particles.h5", "fields.h5") {
            Err(e) if self.json["status"] == "ok" => Err(e.to_string()),
            _ => Ok(()),
        }
    }

    /// The wall-clock seconds of each stage of both solvers, and of their waits for data,
    /// as `(name, seconds)` (the stage order of `docs/protocol.md`).
    fn stage_times(record: &Record) -> Vec<(String, f64)> {
        let mut v = Vec::new();
        for (i, role) in ["fluid", "dem"].into_iter().enumerate() {
            v.extend(Self::named_stages(record, i));
            v.push((format!("{role}_wait_data"), record.wait_data_s[i]));
        }
        v
    }

    /// The stages of role `i` (0 fluid, 1 dem) under the names the solver gave; a slot it
    /// left unnamed shows only where it holds time.
    fn named_stages(record: &Record, i: usize) -> Vec<(String, f64)> {
        let role = ["fluid", "dem"][i];
        record.stages[i]
            .iter()
            .enumerate()
            .filter_map(|(k, &t)| match record.stage_names[i].get(k) {
                Some(name) => Some((name.clone(), t)),
                None => (t != 0.0).then(|| (format!("{role}_stage_{k}"), t)),
            })
            .collect()
    }

    /// The per-stage timers as one line for the end of a run.
    pub fn stage_line(record: &Record) -> String {
        let parts: Vec<String> = Self::stage_times(record)
            .iter()
            .map(|(n, t)| format!("{n} {t:.2}"))
            .collect();
        format!("slurry: seconds per stage: {}", parts.join(", "))
    }

    fn write_h5(
        &self,
        out: &Path,
        config: &Config,
        record: &Record,
    ) -> Result<(), slurry_kit::output::OutputError> {
        let h5 = H5Writer::create(&out.join("run.h5"))?;
        h5.write_config(&config.to_toml())?;
        h5.write_provenance("slurry")?;
        h5.write_timeseries(&[
            ("time", &record.time),
            ("wall_shear_stress", &record.wall_shear_stress),
            ("wall_contact_stress", &record.wall_contact_stress),
            ("relative_viscosity", &record.relative_viscosity),
            ("kinetic_energy_fluid", &record.kinetic_energy_fluid),
            ("kinetic_energy_particles", &record.kinetic_energy_particles),
            ("mean_coordination_number", &record.mean_coordination_number),
            ("max_divergence", &record.max_divergence),
            ("particle_stress_xy", &record.particle_stress_xy),
            ("apparent_solid_fraction", &record.apparent_solid_fraction),
            ("interparticle_stress_xy", &record.interparticle_stress_xy),
        ])?;
        h5.write_timeseries_rows("coordination_histogram", &record.coordination_histogram)?;
        // Per-stage wall-clock seconds summed over the run (fluid stages, then dem stages).
        let timings = Self::stage_times(record);
        let timings: Vec<(&str, f64)> = timings.iter().map(|(n, t)| (n.as_str(), *t)).collect();
        h5.write_scalars("timings", &timings, "s")?;
        for (group, file) in [("particles", "particles.h5"), ("fields", "fields.h5")] {
            if out.join(file).exists() {
                h5.link_external(group, file)?;
            }
        }
        h5.close()
    }
}
