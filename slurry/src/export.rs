//! `slurry export DIR`: a run's time series and particle snapshots as CSV files in
//! `DIR/export/` (for pandas and spreadsheets), beside `run.h5`: `timeseries.csv` (one
//! row per sample, the columns of `/timeseries` with their units in the header) and
//! `particles_<step>.csv` per snapshot (one row per particle).

use std::fmt::Write;
use std::path::Path;

use crate::{EXIT_CONFIG, EXIT_FAILED};
use slurry_kit::output::{TIMESERIES, units_of};

/// Writes the CSV files; exit 2 if `dir` holds no `run.h5`, 1 if it cannot be read.
pub(crate) fn export(dir: &Path) -> u8 {
    let h5 = dir.join("run.h5");
    if !h5.is_file() {
        eprintln!(
            "slurry: {} has no run.h5: is it the folder of a run?",
            dir.display()
        );
        return EXIT_CONFIG;
    }
    match write_all(dir, &h5) {
        Ok(files) => {
            eprintln!(
                "slurry: wrote {} CSV files into {}",
                files,
                dir.join("export").display()
            );
            0
        }
        Err(e) => {
            eprintln!("slurry: export of {}: {e}", dir.display());
            EXIT_FAILED
        }
    }
}

/// A value as CSV text: whole numbers (counts) as integers, the rest in full precision.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn header(name: &str) -> String {
    match units_of(name) {
        Some(u) => format!("{name} [{u}]"),
        None => name.to_owned(),
    }
}

fn write_all(dir: &Path, h5: &Path) -> Result<usize, String> {
    let e = |what: &str| {
        let what = what.to_owned();
        move |x: hdf5::Error| format!("{what}: {x}")
    };
    let file = hdf5::File::open(h5).map_err(e("opening run.h5"))?;
    let out = dir.join("export");
    std::fs::create_dir_all(&out).map_err(|x| format!("creating {}: {x}", out.display()))?;
    let mut files = 0;
    if let Ok(g) = file.group("timeseries") {
        let mut names = g.member_names().map_err(e("listing /timeseries"))?;
        // The contract's series first, in their order, then the rest by name.
        names.sort_by_key(|n| {
            (
                TIMESERIES
                    .iter()
                    .position(|t| t == n)
                    .unwrap_or(TIMESERIES.len()),
                n.clone(),
            )
        });
        let mut columns: Vec<(String, Vec<f64>)> = Vec::new();
        for n in &names {
            let d = g.dataset(n).map_err(e("reading /timeseries"))?;
            if d.ndim() == 2 {
                let rows = d.read_2d::<f64>().map_err(e("reading /timeseries"))?;
                for (k, col) in rows.columns().into_iter().enumerate() {
                    columns.push((format!("{n}_{k} [particles]"), col.to_vec()));
                }
            } else {
                columns.push((
                    header(n),
                    d.read_raw::<f64>().map_err(e("reading /timeseries"))?,
                ));
            }
        }
        let rows = columns.iter().map(|(_, c)| c.len()).max().unwrap_or(0);
        let mut text = columns
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(",");
        text.push('\n');
        for r in 0..rows {
            let cells: Vec<String> = columns
                .iter()
                .map(|(_, c)| c.get(r).map_or(String::new(), |v| number(*v)))
                .collect();
            text += &cells.join(",");
            text.push('\n');
        }
        let path = out.join("timeseries.csv");
        std::fs::write(&path, text).map_err(|x| format!("writing {}: {x}", path.display()))?;
        files += 1;
    }
    // `/particles` is an external link to particles.h5 in a coupled run.
    if let Ok(g) = file.group("particles") {
        let mut steps = g.member_names().map_err(e("listing /particles"))?;
        steps.sort();
        for step in steps {
            let s = g.group(&step).map_err(e("reading a particle snapshot"))?;
            let time: f64 = s
                .attr("time")
                .and_then(|a| a.read_scalar())
                .unwrap_or(f64::NAN);
            let ids = s
                .dataset("id")
                .and_then(|d| d.read_raw::<u64>())
                .map_err(e("reading particle ids"))?;
            let radius = s
                .dataset("radius")
                .and_then(|d| d.read_raw::<f64>())
                .map_err(e("reading particle radii"))?;
            let vectors = [
                ("position", ["x", "y", "z"]),
                ("velocity", ["vx", "vy", "vz"]),
                ("angular_velocity", ["wx", "wy", "wz"]),
                ("force_hydro", ["fx", "fy", "fz"]),
                ("torque_hydro", ["tx", "ty", "tz"]),
            ];
            let mut data = Vec::new();
            let mut text = String::from("id,time [s],radius [m]");
            for (name, cols) in &vectors {
                let Ok(d) = s.dataset(name) else { continue };
                let a = d.read_2d::<f64>().map_err(e("reading a particle array"))?;
                let unit = units_of(name).unwrap_or("");
                for c in cols {
                    let _ = write!(text, ",{c} [{unit}]");
                }
                data.push(a);
            }
            text.push('\n');
            for (i, id) in ids.iter().enumerate() {
                let _ = write!(text, "{id},{time:e},{:e}", radius[i]);
                for a in &data {
                    for k in 0..3 {
                        let _ = write!(text, ",{:e}", a[[i, k]]);
                    }
                }
                text.push('\n');
            }
            let path = out.join(format!("particles_{step}.csv"));
            std::fs::write(&path, text).map_err(|x| format!("writing {}: {x}", path.display()))?;
            files += 1;
        }
    }
    Ok(files)
}
