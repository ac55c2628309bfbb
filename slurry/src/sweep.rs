//! `slurry sweep CONFIG --vary KEY=V1,V2,...`: one run per value, each in
//! its own folder, then `sweep.csv`, `sweep.png` (η_r with error bars beside the empirical
//! curves) and `coordination.png` (the coordination number distribution of each run).

use std::path::{Path, PathBuf};

use crate::empirical;
use crate::rheology::mean_spread;
use crate::run::Overrides;
use crate::validate::{Start, validate};
use serde_json::Value;
use slurry_scene::config::Config;

use crate::plot::{Point, ViscosityPlot, coordination_plot, viscosity_plot};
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
    /// The value of the first key (the plot's abscissa).
    value: String,
    /// The values of the first key of each axis (the table's first column).
    label: String,
    /// The index of the run's values on the other axes (one plotted series each).
    series: usize,
    /// The value of every varied key (the first is `value`).
    values: Vec<String>,
    /// The point's folder: its run's, or with seeds the one holding a run per seed.
    dir: PathBuf,
    /// The runs of the point, one per seed: the seed, the run's folder, its summary.
    runs: Vec<(u64, PathBuf, Option<Value>)>,
}

impl Row {
    /// The first run's summary (the config and what does not change with the seed).
    fn summary(&self) -> Option<&Value> {
        self.runs.iter().find_map(|(_, _, s)| s.as_ref())
    }
    fn values_of<'a>(
        &'a self,
        get: impl Fn(&Value) -> Option<f64> + 'a,
    ) -> impl Iterator<Item = f64> + 'a {
        self.runs
            .iter()
            .map(move |(_, _, s)| s.as_ref().and_then(&get).unwrap_or(f64::NAN))
    }
    /// The mean over the seeds of a summary value (the value itself for one seed).
    fn f(&self, key: &str) -> f64 {
        mean_spread(self.values_of(|s| s[key].as_f64())).0
    }
    /// The sample standard deviation over the seeds of a summary value (NaN for one).
    fn spread(&self, key: &str) -> f64 {
        mean_spread(self.values_of(|s| s[key].as_f64())).1
    }
    /// The standard error over the seeds of the mean of a summary value (NaN for one),
    /// over the runs that gave one.
    fn seed_stderr(&self, key: &str) -> f64 {
        let n = self
            .values_of(|s| s[key].as_f64())
            .filter(|x| x.is_finite())
            .count();
        self.spread(key) / (n as f64).sqrt()
    }
    fn empirical(&self, key: &str) -> f64 {
        mean_spread(self.values_of(|s| s["empirical"][key].as_f64())).0
    }
    /// The caveat tags of the point's runs, each once, `none` when they have none (empty
    /// without a summary).
    fn caveats(&self) -> String {
        let mut tags: Vec<String> = Vec::new();
        for (_, _, s) in &self.runs {
            let Some(s) = s else { continue };
            let t = crate::caveats::tags_of(s);
            for tag in t.split("; ").filter(|t| *t != "none") {
                if !tags.iter().any(|x| x == tag) {
                    tags.push(tag.to_owned());
                }
            }
        }
        if self.summary().is_none() {
            String::new()
        } else if tags.is_empty() {
            "none".into()
        } else {
            tags.join("; ")
        }
    }
    /// `ok` when every run is, else the first problem and how many runs had one.
    fn status(&self) -> String {
        let statuses: Vec<String> = self
            .runs
            .iter()
            .map(|(_, _, s)| {
                s.as_ref()
                    .and_then(|s| s["status"].as_str().map(str::to_owned))
                    .unwrap_or_else(|| "no summary.json".to_owned())
            })
            .collect();
        let bad: Vec<&String> = statuses.iter().filter(|s| *s != "ok").collect();
        match (bad.first(), self.runs.len()) {
            (None, _) => "ok".into(),
            (Some(first), 1) => (*first).clone(),
            (Some(first), n) => format!("{} of {n} seeds: {first}", bad.len()),
        }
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
    "batchelor_green",
    "mori_ototake_052",
    "mori_ototake_057",
    "krieger_dougherty_064",
    "eilers_064",
    "mooney_135",
    "thomas",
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
    text += ",seeds,relative_viscosity_seed_spread,relative_viscosity_seed_stderr,mean_coordination_number_seed_spread,caveats,status,dir\n";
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
            ",{},{},{},{}",
            r.runs.len(),
            r.spread("relative_viscosity"),
            r.seed_stderr("relative_viscosity"),
            r.spread("mean_coordination_number")
        );
        text += &format!(
            ",{},{},{}\n",
            csv_field(&r.caveats()),
            csv_field(&r.status()),
            csv_field(&r.dir.display().to_string())
        );
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// One axis of a sweep: keys changed together (zipped `--vary`), or one `--grid` key.
struct Axis {
    keys: Vec<String>,
    /// `values[i][k]`: the i-th value of key k.
    values: Vec<Vec<String>>,
}

/// Parses `KEY=V1,V2,...` (`flag` names the option in errors).
fn parse_list(v: &str, flag: &str) -> Result<(String, Vec<String>), String> {
    let Some((key, list)) = v.split_once('=') else {
        return Err(format!(
            "{flag} '{v}': expected KEY=V1,V2,... (e.g. particles.volume_fraction=0.05,0.1)"
        ));
    };
    let values = split_values(list);
    if values.is_empty() {
        return Err(format!("{flag} {key}: no values given"));
    }
    Ok((key.trim().to_owned(), values))
}

/// The axes of a sweep: the zipped `--vary` keys as one axis (first), then one axis per
/// `--grid` key. The runs are their Cartesian product.
fn axes(vary: &[String], grid: &[String]) -> Result<Vec<Axis>, String> {
    let mut axes = Vec::new();
    let mut zipped: Vec<(String, Vec<String>)> = Vec::new();
    for v in vary {
        zipped.push(parse_list(v, "--vary")?);
    }
    if let Some((key, first)) = zipped.first() {
        if let Some((k, v)) = zipped.iter().find(|(_, v)| v.len() != first.len()) {
            return Err(format!(
                "--vary {k} has {} values and --vary {key} has {}: zipped keys need equal counts (--grid KEY=... gives every combination instead)",
                v.len(),
                first.len()
            ));
        }
        axes.push(Axis {
            keys: zipped.iter().map(|(k, _)| k.clone()).collect(),
            values: (0..first.len())
                .map(|i| zipped.iter().map(|(_, v)| v[i].clone()).collect())
                .collect(),
        });
    }
    for g in grid {
        let (key, values) = parse_list(g, "--grid")?;
        axes.push(Axis {
            keys: vec![key],
            values: values.into_iter().map(|v| vec![v]).collect(),
        });
    }
    let mut seen = std::collections::BTreeSet::new();
    for k in axes.iter().flat_map(|a| &a.keys) {
        if !seen.insert(k.as_str()) {
            return Err(format!("{k} is swept twice (in --vary or --grid)"));
        }
    }
    if axes.is_empty() {
        return Err("sweep needs --vary KEY=V1,V2,... or --grid KEY=V1,V2,...".into());
    }
    Ok(axes)
}

/// One run of a sweep: the value of each swept key (in the order of the axes' keys), and
/// its series: the index of its values on every axis but the first (the plot's abscissa).
struct Case {
    values: Vec<String>,
    series: usize,
}

/// The Cartesian product of the axes, the first axis fastest (one series after another).
fn product(axes: &[Axis]) -> Vec<Case> {
    let mut cases = vec![Case {
        values: Vec::new(),
        series: 0,
    }];
    for (n, axis) in axes.iter().enumerate().rev() {
        let mut next = Vec::new();
        for c in &cases {
            for v in &axis.values {
                let mut values = v.clone();
                values.extend(c.values.iter().cloned());
                next.push(Case {
                    values,
                    series: if n == 0 {
                        c.series
                    } else {
                        c.series * axis.values.len()
                            + axis.values.iter().position(|x| x == v).unwrap_or(0)
                    },
                });
            }
        }
        cases = next;
    }
    cases
}

/// How a run of the sweep starts (`--resume` decides it from what its folder holds).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RunStart {
    /// Into a new or empty folder.
    New,
    /// Anew, replacing a run of the same case that left no checkpoint to resume from.
    Again,
    /// From the latest checkpoint of the interrupted run in the folder.
    Resume,
}

/// What `--resume` does with one run of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Resumed {
    /// It finished earlier (`summary.json`: status ok): its results are kept.
    Kept,
    /// It is run as [`RunStart`] says.
    Run(RunStart),
}

/// The share of a run of `steps` fluid steps in `dir` still to run after its latest
/// checkpoint (1 without one).
fn left_of(dir: &Path, steps: u64) -> f64 {
    let done = slurry_kit::checkpoint::latest(dir)
        .ok()
        .flatten()
        .map_or(0.0, |(step, _)| step as f64 / steps.max(1) as f64);
    (1.0 - done).clamp(0.0, 1.0)
}

/// What `--resume` does with the run folder `dir` of a case whose resolved config is
/// `expected`. A folder holding a run of another config is refused (the sweep's arguments
/// changed), so the sweep never mixes runs of two sweeps.
fn resume_state(dir: &Path, expected: &Config) -> Result<Resumed, String> {
    let empty = std::fs::read_dir(dir).map_or(true, |mut d| d.next().is_none());
    if empty {
        return Ok(Resumed::Run(RunStart::New));
    }
    let show = dir.display();
    let Ok(text) = std::fs::read_to_string(dir.join("config.toml")) else {
        // Killed before it wrote its config: nothing of it to keep.
        return if dir.join(".slurry-run").is_file() {
            Ok(Resumed::Run(RunStart::Again))
        } else {
            Err(format!(
                "{show} holds no run of this sweep (no config.toml): remove it, or give \
                 --overwrite to run the whole sweep anew"
            ))
        };
    };
    let found = Config::parse(&text, &[]).map_err(|e| {
        format!("{show}/config.toml does not load ({e}): remove the folder to run it anew")
    })?;
    if found != *expected {
        let (want, have) = (expected.to_toml(), found.to_toml());
        let differs = want
            .lines()
            .zip(have.lines())
            .find(|(a, b)| a != b)
            .map(|(a, b)| format!(" (it has `{b}`, this sweep gives `{a}`)"))
            .unwrap_or_default();
        return Err(format!(
            "{show} holds a run of another config{differs}: resume with the sweep's own \
             arguments, or give --overwrite to run the whole sweep anew"
        ));
    }
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
    let finished = serde_json::from_str::<Value>(&summary).is_ok_and(|j| j["status"] == "ok");
    Ok(if finished {
        Resumed::Kept
    } else if dir.join("checkpoints").join("latest").is_file() {
        Resumed::Run(RunStart::Resume)
    } else {
        Resumed::Run(RunStart::Again)
    })
}

/// Runs the sweep; `run(dir, sets, start)` runs one case and returns its exit code. Every
/// case is first checked as `slurry run` would check it ([`validate`]). With `overwrite`
/// an earlier sweep in `out` is replaced whole (its run folders too); with `resume` the
/// interrupted sweep in `out`, started with the same arguments, goes on: its finished
/// runs are kept, an interrupted one continues from its latest checkpoint (bitwise where
/// it would have ended), the others run.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sweep(
    config: &Path,
    vary: &[String],
    grid: &[String],
    out: &Path,
    overrides: &Overrides,
    transport: crate::Transport,
    (overwrite, resume): (bool, bool),
    seeds: u64,
    mut run: impl FnMut(&Path, &[String], RunStart) -> u8,
) -> u8 {
    if seeds == 0 {
        eprintln!("slurry: --seeds 0: allowed 1 or more (particle seeds per point)");
        return EXIT_CONFIG;
    }
    let axes = match axes(vary, grid) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("slurry: {e}");
            return EXIT_CONFIG;
        }
    };
    let keys: Vec<String> = axes.iter().flat_map(|a| a.keys.clone()).collect();
    let series_count: usize = axes[1..].iter().map(|a| a.values.len()).product();
    // Every case is checked before the first one starts.
    let mut cases = Vec::new();
    for (i, case) in product(&axes).into_iter().enumerate() {
        let mut s = overrides.sets.clone();
        for (k, v) in keys.iter().zip(&case.values) {
            s.push(format!("{k}={v}"));
        }
        let start = Start {
            transport,
            by_hand: &[],
        };
        match validate(config, &overrides.unsets, &s, &start) {
            Ok(valid) => {
                let estimate = crate::check::estimated_seconds(&valid);
                cases.push((i, case, s, valid.plan, valid.config, estimate));
            }
            Err(e) => {
                let what: Vec<String> = keys
                    .iter()
                    .zip(&case.values)
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect();
                eprintln!("slurry: sweep value {}: {e}", what.join(", "));
                return EXIT_CONFIG;
            }
        }
    }
    // The first key of each axis names a run (its folder, its line of the table).
    let firsts: Vec<usize> = axes
        .iter()
        .scan(0, |at, a| {
            let first = *at;
            *at += a.keys.len();
            Some(first)
        })
        .collect();
    // Each run's folder, sets and resolved config; seeds base, base + 1, ...: the
    // config's own seed first.
    let mut points = Vec::new();
    for (i, case, s, plan, valid, estimate) in cases {
        let label: Vec<&str> = firsts.iter().map(|&k| case.values[k].as_str()).collect();
        let dir = out.join(folder(i, &label.join("_")));
        let label = label.join(", ");
        let runs: Vec<_> = (0..seeds)
            .map(|k| {
                let seed = valid.particles.seed.wrapping_add(k);
                let mut expected = valid.clone();
                expected.particles.seed = seed;
                if seeds > 1 {
                    let mut sets = s.clone();
                    sets.push(format!("particles.seed={seed}"));
                    (seed, dir.join(format!("seed_{seed}")), sets, expected)
                } else {
                    (seed, dir.clone(), s.clone(), expected)
                }
            })
            .collect();
        points.push((case, label, dir, (plan, estimate), runs));
    }
    // With --resume, what each run's folder holds decides how it goes on, and all of it is
    // checked before anything runs.
    let mut starts = Vec::new();
    if resume {
        if !crate::out_dir::is_sweep(out) {
            eprintln!(
                "slurry: --resume: {} holds no sweep to continue: leave out --resume to start one",
                out.display()
            );
            return EXIT_CONFIG;
        }
        for (_, _, dir, _, runs) in &points {
            // A point run with another number of seeds holds its runs elsewhere.
            let single = dir.join("config.toml").is_file();
            let ensemble = std::fs::read_dir(dir).is_ok_and(|d| {
                d.filter_map(Result::ok)
                    .any(|e| e.file_name().to_string_lossy().starts_with("seed_"))
            });
            if (seeds > 1 && single) || (seeds == 1 && ensemble) {
                eprintln!(
                    "slurry: cannot resume the sweep: {} holds {} and this sweep asks for {seeds}: \
                     resume with the sweep's own --seeds, or give --overwrite to run it anew",
                    dir.display(),
                    if single {
                        "the run of one seed"
                    } else {
                        "runs of several seeds"
                    }
                );
                return EXIT_CONFIG;
            }
            for (_, run_dir, _, expected) in runs {
                match resume_state(run_dir, expected) {
                    Ok(r) => starts.push(r),
                    Err(e) => {
                        eprintln!("slurry: cannot resume the sweep: {e}");
                        return EXIT_CONFIG;
                    }
                }
            }
        }
    } else {
        if let Err(e) = crate::out_dir::prepare(out, crate::out_dir::Kind::Sweep, overwrite) {
            eprintln!("slurry: {e}");
            return EXIT_CONFIG;
        }
        starts.resize(points.len() * seeds as usize, Resumed::Run(RunStart::New));
    }
    // What is left to run, by `slurry check`'s estimate (the runs kept by --resume aside,
    // a resumed one from its checkpoint on).
    let mut left: f64 = points
        .iter()
        .flat_map(|(_, _, _, (plan, estimate), runs)| {
            runs.iter()
                .map(move |(_, run_dir, _, _)| (run_dir, plan.macro_steps, *estimate))
        })
        .zip(&starts)
        .map(|((run_dir, steps, t), start)| match start {
            Resumed::Kept => 0.0,
            Resumed::Run(RunStart::Resume) => t * left_of(run_dir, steps),
            Resumed::Run(_) => t,
        })
        .fold(0.0, |sum, t| sum + t);
    let mut starts = starts.into_iter();
    eprintln!(
        "slurry: sweep of {} over {} runs into {}: about {} here by slurry check's estimate \
         (each run to its last strain; a run to a steady state can stop sooner)",
        keys.join(", "),
        points.len() as u64 * seeds,
        out.display(),
        crate::check::human_seconds(left)
    );
    let started = std::time::Instant::now();
    let mut rows = Vec::new();
    let mut failed = 0;
    let mut interrupted = false;
    let total = points.len() as u64 * seeds;
    let mut n = 0;
    'points: for (case, label, dir, (plan, estimate), point_runs) in points {
        let what: Vec<String> = firsts
            .iter()
            .map(|&k| format!("{} = {}", keys[k], case.values[k]))
            .collect();
        let mut runs = Vec::new();
        for (seed, run_dir, sets, _) in point_runs {
            n += 1;
            let start = starts.next().unwrap_or(Resumed::Run(RunStart::New));
            // The estimate of this run (a resumed one from its checkpoint on) and of those
            // after it.
            let estimate = match start {
                Resumed::Run(RunStart::Resume) => estimate * left_of(&run_dir, plan.macro_steps),
                _ => estimate,
            };
            let cost = if start == Resumed::Kept {
                String::new()
            } else {
                left = (left - estimate).max(0.0);
                format!(
                    ", about {}; then about {} left",
                    crate::check::human_seconds(estimate),
                    crate::check::human_seconds(left)
                )
            };
            eprintln!(
                "slurry: sweep {n}/{total}: {}{} ({} particles, {} fluid steps{cost}) -> {}{}",
                what.join(", "),
                if seeds > 1 {
                    format!(", particles.seed = {seed}")
                } else {
                    String::new()
                },
                plan.particle_count,
                plan.macro_steps,
                run_dir.display(),
                match start {
                    Resumed::Kept => ": finished earlier, kept",
                    Resumed::Run(RunStart::Resume) => ": resumed from its latest checkpoint",
                    Resumed::Run(RunStart::Again) => ": run anew (it left no checkpoint)",
                    Resumed::Run(RunStart::New) => "",
                }
            );
            if seeds > 1
                && let Err(e) = std::fs::create_dir_all(&dir)
            {
                eprintln!("slurry: cannot create {}: {e}", dir.display());
                return EXIT_FAILED;
            }
            let code = match start {
                Resumed::Kept => 0,
                Resumed::Run(how) => run(&run_dir, &sets, how),
            };
            let summary = std::fs::read_to_string(run_dir.join("summary.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            runs.push((seed, run_dir, summary));
            if code == EXIT_INTERRUPTED {
                interrupted = true;
            }
            if code != 0 && code != EXIT_INTERRUPTED {
                failed += 1;
            }
            if interrupted {
                break;
            }
        }
        rows.push(Row {
            value: case.values[0].clone(),
            label,
            values: case.values.clone(),
            series: case.series,
            dir,
            runs,
        });
        if interrupted {
            break 'points;
        }
    }
    let csv = out.join("sweep.csv");
    if let Err(e) = write_csv(&csv, &keys, &rows) {
        eprintln!("slurry: {e}");
        return EXIT_FAILED;
    }
    if seeds > 1 {
        // Every run on its own row too, with its seed.
        let mut run_keys = keys.clone();
        run_keys.push("particles.seed".into());
        let per_run: Vec<Row> = rows
            .iter()
            .flat_map(|r| {
                r.runs.iter().map(|(seed, dir, summary)| {
                    let mut values = r.values.clone();
                    values.push(seed.to_string());
                    Row {
                        value: r.value.clone(),
                        label: r.label.clone(),
                        values,
                        series: r.series,
                        dir: dir.clone(),
                        runs: vec![(*seed, dir.clone(), summary.clone())],
                    }
                })
            })
            .collect();
        if let Err(e) = write_csv(&out.join("runs.csv"), &run_keys, &per_run) {
            eprintln!("slurry: {e}");
            return EXIT_FAILED;
        }
    }
    if let Err(e) = plots(out, &keys, &rows, &series_names(&axes, series_count)) {
        eprintln!("slurry: {e}");
        return EXIT_FAILED;
    }
    eprintln!(
        "slurry: sweep of {}: {:.1} s wall",
        keys.join(", "),
        started.elapsed().as_secs_f64()
    );
    let key = firsts
        .iter()
        .map(|&k| keys[k].as_str())
        .collect::<Vec<_>>()
        .join(", ");
    eprintln!(
        "  {key:>28}  {:>10}  {:>9}  {:>10}  {:>6}  {:>6}  status; caveats",
        "eta_r", "stderr", "stresslet", "phi", "Z"
    );
    if seeds > 1 {
        eprintln!(
            "  (the mean over {seeds} particle seeds; stderr is the standard error of that mean over the seeds, the spread in sweep.csv, each run in runs.csv)"
        );
    }
    for r in &rows {
        let caveats = r.caveats();
        let err = if r.runs.len() > 1 {
            r.seed_stderr("relative_viscosity")
        } else {
            r.f("relative_viscosity_stderr")
        };
        eprintln!(
            "  {:>28}  {:>10.5}{} {:>9.2e}  {:>10.5}  {:>6.4}  {:>6.3}  {}; caveats: {}",
            r.label,
            r.f("relative_viscosity"),
            if caveats == "none" { " " } else { "*" },
            err,
            r.f("relative_viscosity_stresslet"),
            r.f("volume_fraction"),
            r.f("mean_coordination_number"),
            r.status(),
            if caveats.is_empty() { "-" } else { &caveats }
        );
    }
    if rows
        .iter()
        .any(|r| !matches!(r.caveats().as_str(), "none" | ""))
    {
        eprintln!(
            "  * the run carries caveats (its summary.json physics.caveats says what they mean)"
        );
    }
    eprintln!("slurry: wrote {} and the plots beside it", csv.display());
    if interrupted {
        EXIT_INTERRUPTED
    } else if failed > 0 {
        let runs: usize = rows.iter().map(|r| r.runs.len()).sum();
        eprintln!("slurry: {failed} of {runs} runs failed");
        EXIT_FAILED
    } else {
        0
    }
}

/// The name of each series: the values of the axes after the first (empty for one).
fn series_names(axes: &[Axis], count: usize) -> Vec<String> {
    if axes.len() < 2 {
        return vec![String::new()];
    }
    (0..count)
        .map(|mut s| {
            // [`product`] makes the second axis the lowest digit of a series' index.
            let mut parts = Vec::new();
            for a in &axes[1..] {
                let v = &a.values[s % a.values.len()];
                s /= a.values.len();
                parts.push(format!("{} = {}", a.keys[0], v[0]));
            }
            parts.join(", ")
        })
        .collect()
}

/// Whether a sweep's plot takes D/L (particle diameter over wall gap, one value per run in
/// `dl`) as its abscissa, as the paper's Fig. 4 does: where the box is varied and D/L
/// changes with it. A box scaled with the diameter keeps D/L: the first key's values then.
fn gap_axis(keys: &[String], dl: &[f64]) -> bool {
    keys.iter().any(|k| k == "domain.size")
        && dl.iter().all(|x| x.is_finite())
        && dl.iter().any(|x| (x - dl[0]).abs() > 1e-9 * dl[0].abs())
}

fn plots(out: &Path, keys: &[String], rows: &[Row], series: &[String]) -> Result<(), String> {
    let key = keys[0].as_str();
    let phi_axis = matches!(key, "particles.volume_fraction" | "particles.count");
    let dl: Vec<f64> = rows.iter().map(|r| r.f("diameter_over_gap")).collect();
    let dl_axis = !phi_axis && gap_axis(keys, &dl);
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
            // With seeds, the standard error of the ensemble mean (each trajectory's own
            // block-averaged error understates it where trajectories diverge).
            err: if r.runs.len() > 1 {
                r.seed_stderr("relative_viscosity")
            } else {
                r.f("relative_viscosity_stderr")
            },
            members: if r.runs.len() > 1 {
                r.values_of(|s| s["relative_viscosity"].as_f64()).collect()
            } else {
                Vec::new()
            },
            y_stresslet: r.f("relative_viscosity_stresslet"),
            caveats: !matches!(r.caveats().as_str(), "none" | ""),
            series: r.series,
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
    let title = format!("relative viscosity: {}", conditions(rows, keys));
    viscosity_plot(
        &out.join("sweep.png"),
        &ViscosityPlot {
            title: title.clone(),
            x_label: label,
            points: &points,
            phi_axis,
            reference: &reference,
            log_x,
            series,
        },
    )?;
    let dists: Vec<(String, Vec<f64>)> = rows
        .iter()
        .filter_map(|r| {
            // The mean over the seeds of each bin.
            let per_run: Vec<Vec<f64>> = r
                .runs
                .iter()
                .filter_map(|(_, _, s)| {
                    let a = s.as_ref()?["coordination_distribution"].as_array()?.clone();
                    Some(a.iter().map(|v| v.as_f64().unwrap_or(0.0)).collect())
                })
                .collect();
            let bins = per_run.iter().map(Vec::len).max()?;
            let d: Vec<f64> = (0..bins)
                .map(|k| {
                    per_run
                        .iter()
                        .map(|v| v.get(k).copied().unwrap_or(0.0))
                        .sum::<f64>()
                        / per_run.len() as f64
                })
                .collect();
            Some((
                match series.get(r.series).filter(|s| !s.is_empty()) {
                    Some(name) => format!("{key} = {}, {name}", r.value),
                    None => format!("{key} = {}", r.value),
                },
                d,
            ))
        })
        .collect();
    if !dists.is_empty() {
        let title = format!("coordination numbers: {}", conditions(rows, keys));
        coordination_plot(&out.join("coordination.png"), &title, &dists)?;
    }
    Ok(())
}

/// The conditions the runs share, for a plot's title: the particles, the fluid, the
/// shear rate and the volume fraction, each where no varied key changes it.
fn conditions(rows: &[Row], keys: &[String]) -> String {
    let Some(c) = rows.iter().find_map(Row::summary) else {
        return String::new();
    };
    let cfg = &c["config"];
    let varied = |prefix: &str| keys.iter().any(|k| k.starts_with(prefix));
    let mut parts = Vec::new();
    let d = cfg["particles"]["diameter"].as_f64();
    if let (false, Some(d)) = (varied("particles.diameter"), d) {
        parts.push(format!("d = {:.3} µm", d * 1e6));
    }
    let phi = c["volume_fraction"].as_f64();
    if let (false, Some(phi)) = (
        varied("particles.volume_fraction") || varied("particles.count"),
        phi,
    ) {
        parts.push(format!("φ = {phi:.3}"));
    }
    if let (false, Some(mu)) = (
        varied("fluid.viscosity"),
        cfg["fluid"]["viscosity"].as_f64(),
    ) {
        parts.push(format!("μ = {mu:.3e} Pa s"));
    }
    if let (false, Some(rate)) = (varied("shear.rate"), c["mean_shear_rate"].as_f64()) {
        parts.push(format!("shear rate {rate:.1e} 1/s"));
    }
    let zeta = cfg["dlvo"]["zeta_potential"].as_f64();
    let dlvo = cfg["dlvo"]["enabled"].as_bool() == Some(true);
    if let (false, true, Some(z)) = (varied("dlvo.zeta_potential"), dlvo, zeta) {
        parts.push(format!("ζ = {:.0} mV", z * 1e3));
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two `--grid` axes after the zipped one: every run's series is named by its own
    /// values on them.
    #[test]
    fn a_box_scaled_with_the_diameter_is_not_plotted_against_d_over_l() {
        let keys = |k: &[&str]| k.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let both = keys(&["particles.diameter", "domain.size"]);
        assert!(!gap_axis(&both, &[0.108, 0.108, 0.108]));
        assert!(gap_axis(&both, &[0.108, 0.216, 0.36]));
        assert!(gap_axis(&keys(&["domain.size"]), &[0.1, 0.2]));
        assert!(!gap_axis(&keys(&["shear.rate"]), &[0.1, 0.2]));
    }

    #[test]
    fn series_are_named_by_their_values() {
        let axes = super::axes(&["a=1,2".into()], &["b=x,y".into(), "c=p,q,r".into()]).unwrap();
        let names = series_names(&axes, 6);
        for case in product(&axes) {
            let want = format!("b = {}, c = {}", case.values[1], case.values[2]);
            assert_eq!(names[case.series], want, "{:?}", case.values);
        }
        assert_eq!(product(&axes).len(), 12);
    }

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
