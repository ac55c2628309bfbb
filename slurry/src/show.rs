//! `slurry show DIR [DIR ...]`: one table of finished or interrupted runs: the config keys
//! whose values differ between them, η_r with its error bar, the caveats, the status and
//! the wall time. A sweep's folder stands for its runs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::EXIT_CONFIG;

/// One run as its folder holds it.
struct Shown {
    dir: PathBuf,
    /// The resolved config, flattened to dotted keys (empty without `config.toml`).
    keys: BTreeMap<String, String>,
    summary: Option<Value>,
}

impl Shown {
    fn read(dir: &Path) -> Self {
        let keys = std::fs::read_to_string(dir.join("config.toml"))
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .map(|t| {
                let mut keys = BTreeMap::new();
                flatten("", &toml::Value::Table(t), &mut keys);
                keys
            })
            .unwrap_or_default();
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        Self {
            dir: dir.to_owned(),
            keys,
            summary,
        }
    }

    fn f(&self, key: &str) -> f64 {
        self.summary
            .as_ref()
            .and_then(|s| s[key].as_f64())
            .unwrap_or(f64::NAN)
    }

    /// `ok`, the error of a failed or interrupted run (its first clause), or what the
    /// folder says of a run without a summary.
    fn status(&self) -> String {
        match &self.summary {
            Some(s) => {
                let st = s["status"].as_str().unwrap_or("?");
                let short: String = st.split([':', ';']).next().unwrap_or(st).to_owned();
                if st == "ok" {
                    st.to_owned()
                } else if s["checkpoint"]["resume_command"].is_string() {
                    format!("{short} (resumable)")
                } else {
                    short
                }
            }
            None if self.dir.join("checkpoints").is_dir() => {
                "no summary yet (running, or killed; checkpoints present)".into()
            }
            None => "no summary.json".into(),
        }
    }

    fn caveats(&self) -> String {
        self.summary
            .as_ref()
            .map_or_else(|| "-".into(), crate::caveats::tags_of)
    }
}

/// Dotted keys of a TOML value (arrays as their TOML text).
fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

/// The run folders `dir` stands for: itself, or a sweep's runs in folder order.
fn runs_of(dir: &Path) -> Vec<PathBuf> {
    if dir.join("config.toml").is_file() || dir.join("summary.json").is_file() {
        return vec![dir.to_owned()];
    }
    let children = |d: &Path| -> Vec<PathBuf> {
        std::fs::read_dir(d)
            .map(|rd| rd.filter_map(Result::ok).map(|e| e.path()).collect())
            .unwrap_or_default()
    };
    // A sweep's point folders, or with seeds their seed_<n> folders.
    let mut runs: Vec<PathBuf> = children(dir)
        .into_iter()
        .flat_map(|p| {
            if p.join("config.toml").is_file() {
                vec![p]
            } else {
                children(&p)
                    .into_iter()
                    .filter(|q| q.join("config.toml").is_file())
                    .collect()
            }
        })
        .collect();
    runs.sort();
    runs
}

/// Prints the table; exit 2 if a folder holds no run.
pub(crate) fn show(dirs: &[PathBuf]) -> u8 {
    let mut runs = Vec::new();
    for d in dirs {
        let found = runs_of(d);
        if found.is_empty() {
            eprintln!(
                "slurry: {} holds no run (no config.toml or summary.json, nor run folders of a sweep)",
                d.display()
            );
            return EXIT_CONFIG;
        }
        runs.extend(found.iter().map(|r| Shown::read(r)));
    }
    print!("{}", table(&runs));
    0
}

/// The config keys whose values differ between the runs (a key one run lacks differs).
fn differing(runs: &[Shown]) -> Vec<String> {
    let mut all: BTreeMap<&str, ()> = BTreeMap::new();
    for r in runs {
        for k in r.keys.keys() {
            all.insert(k, ());
        }
    }
    all.into_keys()
        .filter(|k| {
            let first = runs[0].keys.get(*k);
            runs.iter().any(|r| r.keys.get(*k) != first)
        })
        .map(str::to_owned)
        .collect()
}

fn table(runs: &[Shown]) -> String {
    let keys = differing(runs);
    let mut header = vec!["run".to_owned()];
    header.extend(keys.iter().cloned());
    header.extend(
        ["eta_r", "±", "phi", "Z", "wall_s", "status", "caveats"]
            .iter()
            .map(|s| s.to_string()),
    );
    let fmt = |x: f64, spec: &str| -> String {
        if !x.is_finite() {
            return "-".into();
        }
        match spec {
            "e" => format!("{x:.1e}"),
            "1" => format!("{x:.1}"),
            "3" => format!("{x:.3}"),
            "4" => format!("{x:.4}"),
            _ => format!("{x:.5}"),
        }
    };
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let mut row = vec![r.dir.display().to_string()];
            row.extend(
                keys.iter()
                    .map(|k| r.keys.get(k).cloned().unwrap_or_else(|| "-".into())),
            );
            row.push(fmt(r.f("relative_viscosity"), "5"));
            row.push(fmt(r.f("relative_viscosity_stderr"), "e"));
            row.push(fmt(r.f("volume_fraction"), "4"));
            row.push(fmt(r.f("mean_coordination_number"), "3"));
            row.push(fmt(r.f("wall_time_s"), "1"));
            row.push(r.status());
            row.push(r.caveats());
            row
        })
        .collect();
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            std::iter::once(&header[c])
                .chain(rows.iter().map(|r| &r[c]))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| -> String {
        let last = cells.len() - 1;
        let mut s = String::new();
        for (c, cell) in cells.iter().enumerate() {
            if c == last {
                s += cell;
            } else {
                s += &format!("{cell:<w$}  ", w = widths[c]);
            }
        }
        s.trim_end().to_owned() + "\n"
    };
    let mut s = line(&header);
    for r in &rows {
        s += &line(r);
    }
    s + &ensembles(runs, &keys)
}

/// Runs that differ only in `particles.seed` are a seed ensemble: a line each with the
/// mean η_r, its standard error over the seeds and their spread.
fn ensembles(runs: &[Shown], keys: &[String]) -> String {
    const SEED: &str = "particles.seed";
    if !keys.iter().any(|k| k == SEED) {
        return String::new();
    }
    let others: Vec<&String> = keys.iter().filter(|k| *k != SEED).collect();
    let mut groups: BTreeMap<Vec<String>, Vec<f64>> = BTreeMap::new();
    for r in runs {
        let id: Vec<String> = others
            .iter()
            .map(|k| format!("{k} = {}", r.keys.get(*k).map_or("-", String::as_str)))
            .collect();
        groups
            .entry(id)
            .or_default()
            .push(r.f("relative_viscosity"));
    }
    let mut s = String::new();
    for (id, etas) in groups {
        let count = etas.iter().filter(|x| x.is_finite()).count();
        if count < 2 {
            continue;
        }
        let (mean, spread) = crate::rheology::mean_spread(etas.into_iter());
        s += &format!(
            "seed ensemble{}: eta_r {mean:.5} ± {:.1e} (standard error over {} seeds; spread {spread:.1e})\n",
            if id.is_empty() {
                String::new()
            } else {
                format!(" {}", id.join(", "))
            },
            spread / (count as f64).sqrt(),
            count
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(keys: &[(&str, &str)]) -> Shown {
        Shown {
            dir: PathBuf::from("r"),
            keys: keys
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            summary: None,
        }
    }

    #[test]
    fn only_differing_keys_are_columns() {
        let runs = [
            run(&[("shear.rate", "1000.0"), ("domain.cells", "[24, 24, 24]")]),
            run(&[("shear.rate", "10000.0"), ("domain.cells", "[24, 24, 24]")]),
            run(&[
                ("shear.rate", "1000.0"),
                ("domain.cells", "[24, 24, 24]"),
                ("particles.count", "10"),
            ]),
        ];
        assert_eq!(differing(&runs), ["particles.count", "shear.rate"]);
        assert!(differing(&runs[..1]).is_empty());
    }

    #[test]
    fn toml_flattens_to_dotted_keys() {
        let t: toml::Table = "[a]\nb = 1\n[a.c]\nd = [1, 2]\n".parse().unwrap();
        let mut keys = BTreeMap::new();
        flatten("", &toml::Value::Table(t), &mut keys);
        assert_eq!(keys["a.b"], "1");
        assert_eq!(keys["a.c.d"], "[1, 2]");
    }
}
