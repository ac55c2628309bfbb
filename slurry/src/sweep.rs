//! `slurry sweep CONFIG --vary KEY=V1,V2,...`: one run per value, each in
//! its own folder, then `sweep.csv`, `sweep.png` (η_r with error bars beside the empirical
//! curves) and `coordination.png` (the coordination number distribution of each run).

use std::path::{Path, PathBuf};

use crate::empirical;
use serde_json::Value;
use slurry_scene::config::Config;
use slurry_scene::plan::Plan;

use crate::plot::{Point, coordination_plot, viscosity_plot};
use crate::{EXIT_CONFIG, EXIT_FAILED, EXIT_INTERRUPTED};

/// Splits `V1,V2,...` at the commas outside brackets and quotes, so TOML arrays such as
/// `[5e-6,5e-6,1e-5]` stay one value.
pub fn split_values(list: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quoted = false;
    let mut cur = String::new();
    for ch in list.chars() {
        match ch {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if depth == 0 && !quoted => {
                out.push(cur.trim().to_owned());
                cur.clear();
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    if !cur.trim().is_empty() {
        out.push(cur.trim().to_owned());
    }
    out
}

/// A folder name for value `i`: its index and the value with unsafe characters replaced.
fn folder(i: usize, value: &str) -> String {
    let v: String = value
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+' | 'e') {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{i:02}_{}", &v[..v.len().min(40)])
}

/// One row of `sweep.csv`.
struct Row {
    value: String,
    /// The value of every varied key (the first is `value`).
    values: Vec<String>,
    dir: PathBuf,
    summary: Option<Value>,
}

impl Row {
    fn f(&self, key: &str) -> f64 {
        self.summary
            .as_ref()
            .and_then(|s| s[key].as_f64())
            .unwrap_or(f64::NAN)
    }
    fn empirical(&self, key: &str) -> f64 {
        self.summary
            .as_ref()
            .and_then(|s| s["empirical"][key].as_f64())
            .unwrap_or(f64::NAN)
    }
    fn status(&self) -> String {
        self.summary
            .as_ref()
            .and_then(|s| s["status"].as_str().map(str::to_owned))
            .unwrap_or_else(|| "no summary.json".to_owned())
    }
}

const COLUMNS: &[&str] = &[
    "relative_viscosity",
    "relative_viscosity_stderr",
    "relative_viscosity_stresslet",
    "relative_viscosity_stresslet_stderr",
    "relative_viscosity_interparticle",
    "relative_viscosity_particle_stress",
    "apparent_viscosity",
    "mean_shear_rate",
    "volume_fraction",
    "particle_count",
    "mean_coordination_number",
    "apparent_solid_fraction",
    "wall_time_s",
];

const EMPIRICAL: &[&str] = &[
    "einstein",
    "mori_ototake_057",
    "krieger_dougherty_064",
    "mori_ototake_057_at_apparent_solid_fraction",
];

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn write_csv(path: &Path, keys: &[String], rows: &[Row]) -> Result<(), String> {
    let mut text = keys
        .iter()
        .map(|k| csv_field(k))
        .collect::<Vec<_>>()
        .join(",");
    for c in COLUMNS {
        text += &format!(",{c}");
    }
    for c in EMPIRICAL {
        text += &format!(",{c}");
    }
    text += ",status,dir\n";
    for r in rows {
        text += &r
            .values
            .iter()
            .map(|v| csv_field(v))
            .collect::<Vec<_>>()
            .join(",");
        for c in COLUMNS {
            text += &format!(",{}", r.f(c));
        }
        for c in EMPIRICAL {
            text += &format!(",{}", r.empirical(c));
        }
        text += &format!(
            ",{},{}\n",
            csv_field(&r.status()),
            csv_field(&r.dir.display().to_string())
        );
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Runs the sweep; `run(dir, sets)` runs one case and returns its exit code. With
/// `overwrite` an earlier sweep in `out` is replaced whole (its run folders too).
pub fn sweep(
    config: &Path,
    vary: &[String],
    out: &Path,
    sets: &[String],
    overwrite: bool,
    mut run: impl FnMut(&Path, &[String]) -> u8,
) -> u8 {
    // Each --vary is KEY=V1,V2,...; several are zipped (equal lengths): run i sets the i-th
    // value of every key. The first key names the runs and is the plot's abscissa.
    let mut varied: Vec<(String, Vec<String>)> = Vec::new();
    for v in vary {
        let Some((key, list)) = v.split_once('=') else {
            eprintln!(
                "slurry: --vary '{v}': expected KEY=V1,V2,... (e.g. particles.volume_fraction=0.05,0.1)"
            );
            return EXIT_CONFIG;
        };
        let values = split_values(list);
        if values.is_empty() {
            eprintln!("slurry: --vary {key}: no values given");
            return EXIT_CONFIG;
        }
        varied.push((key.trim().to_owned(), values));
    }
    let Some((key, values)) = varied.first().cloned() else {
        eprintln!("slurry: sweep needs --vary KEY=V1,V2,...");
        return EXIT_CONFIG;
    };
    let key = key.as_str();
    if let Some((k, v)) = varied.iter().find(|(_, v)| v.len() != values.len()) {
        eprintln!(
            "slurry: --vary {k} has {} values and --vary {key} has {}: zipped keys need equal counts",
            v.len(),
            values.len()
        );
        return EXIT_CONFIG;
    }
    let keys: Vec<String> = varied.iter().map(|(k, _)| k.clone()).collect();
    // Every case is checked before the first one starts.
    let mut cases = Vec::new();
    for (i, v) in values.iter().enumerate() {
        let mut s = sets.to_vec();
        let mut all = Vec::new();
        for (k, vs) in &varied {
            s.push(format!("{k}={}", vs[i]));
            all.push(vs[i].clone());
        }
        match Config::load(config, &s).and_then(|c| Plan::new(&c).map(|p| (c, p))) {
            Ok((_, plan)) => cases.push((i, v.clone(), all, s, plan)),
            Err(e) => {
                let what: Vec<String> = varied
                    .iter()
                    .map(|(k, vs)| format!("{k} = {}", vs[i]))
                    .collect();
                eprintln!("slurry: sweep value {}: {e}", what.join(", "));
                return EXIT_CONFIG;
            }
        }
    }
    if let Err(e) = crate::out_dir::prepare(out, crate::out_dir::Kind::Sweep, overwrite) {
        eprintln!("slurry: {e}");
        return EXIT_CONFIG;
    }
    eprintln!(
        "slurry: sweep of {key} over {} values into {}",
        cases.len(),
        out.display()
    );
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    let mut failed = 0;
    let mut interrupted = false;
    for (n, (i, v, all, s, plan)) in cases.iter().enumerate() {
        let dir = out.join(folder(*i, v));
        eprintln!(
            "slurry: sweep {}/{}: {key} = {v} ({} particles, {} fluid steps) -> {}",
            n + 1,
            cases.len(),
            plan.particle_count,
            plan.macro_steps,
            dir.display()
        );
        let code = run(&dir, s);
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        rows.push(Row {
            value: v.clone(),
            values: all.clone(),
            dir: dir.clone(),
            summary,
        });
        if code == EXIT_INTERRUPTED {
            interrupted = true;
            break;
        }
        if code != 0 {
            failed += 1;
        }
    }
    let csv = out.join("sweep.csv");
    if let Err(e) = write_csv(&csv, &keys, &rows) {
        eprintln!("slurry: {e}");
        return EXIT_FAILED;
    }
    if let Err(e) = plots(out, &keys, &rows) {
        eprintln!("slurry: {e}");
        return EXIT_FAILED;
    }
    eprintln!(
        "slurry: sweep of {key}: {:.1} s wall",
        started.elapsed().as_secs_f64()
    );
    eprintln!(
        "  {key:>28}  {:>10}  {:>9}  {:>10}  {:>6}  {:>6}  status",
        "eta_r", "stderr", "stresslet", "phi", "Z"
    );
    for r in &rows {
        eprintln!(
            "  {:>28}  {:>10.5}  {:>9.2e}  {:>10.5}  {:>6.4}  {:>6.3}  {}",
            r.value,
            r.f("relative_viscosity"),
            r.f("relative_viscosity_stderr"),
            r.f("relative_viscosity_stresslet"),
            r.f("volume_fraction"),
            r.f("mean_coordination_number"),
            r.status()
        );
    }
    eprintln!("slurry: wrote {} and the plots beside it", csv.display());
    if interrupted {
        EXIT_INTERRUPTED
    } else if failed > 0 {
        eprintln!("slurry: {failed} of {} runs failed", rows.len());
        EXIT_FAILED
    } else {
        0
    }
}

fn plots(out: &Path, keys: &[String], rows: &[Row]) -> Result<(), String> {
    let key = keys[0].as_str();
    let phi_axis = matches!(key, "particles.volume_fraction" | "particles.count");
    // A varied gap is plotted as the paper's Fig. 4 does: against D/L.
    let dl_axis = !phi_axis && keys.iter().any(|k| k == "domain.size");
    let numeric: Vec<f64> = rows
        .iter()
        .map(|r| {
            if phi_axis {
                r.f("volume_fraction")
            } else if dl_axis {
                r.f("diameter_over_gap")
            } else {
                r.value.parse::<f64>().unwrap_or(f64::NAN)
            }
        })
        .collect();
    // Non-numeric values (strings, arrays) are plotted at their index.
    let by_index = numeric.iter().any(|x| !x.is_finite());
    let xs: Vec<f64> = if by_index {
        (0..rows.len()).map(|i| i as f64).collect()
    } else {
        numeric
    };
    let positive = xs.iter().all(|x| *x > 0.0);
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
    let log_x =
        !phi_axis && !dl_axis && !by_index && positive && (key.ends_with("rate") || hi / lo > 20.0);
    let points: Vec<Point> = rows
        .iter()
        .zip(&xs)
        .map(|(r, &x)| Point {
            x,
            y: r.f("relative_viscosity"),
            err: r.f("relative_viscosity_stderr"),
            y_stresslet: r.f("relative_viscosity_stresslet"),
        })
        .collect();
    let mut reference = Vec::new();
    if !phi_axis {
        let phis: Vec<f64> = rows.iter().map(|r| r.f("volume_fraction")).collect();
        // The same φ up to the rounding of the particle count (a few %): the models at the
        // mean φ.
        let phi = phis.iter().sum::<f64>() / phis.len() as f64;
        if phi.is_finite() && phi > 0.0 && phis.iter().all(|p| (p - phi).abs() < 0.05 * phi) {
            reference.push((
                format!("Einstein at φ = {phi:.3}"),
                empirical::einstein(phi),
            ));
            reference.push((
                format!("Mori-Ototake (0.57) at φ = {phi:.3}"),
                empirical::mori_ototake(phi, 0.57),
            ));
        }
    }
    let label = if by_index {
        format!("{key} (index of the value)")
    } else if phi_axis {
        "volume fraction φ".to_owned()
    } else if dl_axis {
        "D/L (particle diameter / wall gap)".to_owned()
    } else {
        key.to_owned()
    };
    viscosity_plot(
        &out.join("sweep.png"),
        &label,
        &points,
        phi_axis,
        &reference,
        log_x,
    )?;
    let dists: Vec<(String, Vec<f64>)> = rows
        .iter()
        .filter_map(|r| {
            let d = r.summary.as_ref()?["coordination_distribution"]
                .as_array()?
                .clone();
            Some((
                format!("{key} = {}", r.value),
                d.iter().map(|v| v.as_f64().unwrap_or(0.0)).collect(),
            ))
        })
        .collect();
    if !dists.is_empty() {
        coordination_plot(&out.join("coordination.png"), &dists)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_split_outside_brackets() {
        assert_eq!(split_values("0.05, 0.1,0.2"), ["0.05", "0.1", "0.2"]);
        assert_eq!(
            split_values("[5e-6,5e-6,5e-6],[5e-6,1e-5,5e-6]"),
            ["[5e-6,5e-6,5e-6]", "[5e-6,1e-5,5e-6]"]
        );
        assert_eq!(
            split_values("\"block\",\"chain\""),
            ["\"block\"", "\"chain\""]
        );
        assert_eq!(folder(3, "[1e-6, 2]"), "03__1e-6__2_");
    }
}
