//! HDF5 output in the layout of the README's Outputs (`run.h5`), written by the
//! process that owns the data.
//!
//! In a coupled run the coupler writes `run.h5` (config, provenance, time
//! series) and links `/particles` to `particles.h5` (written by `dem`) and
//! `/fields` to `fields.h5` (written by `fluid`) with HDF5 external links, so
//! readers see one file. A solver run alone writes everything into `run.h5`.

use std::path::Path;
use std::str::FromStr;

use hdf5::types::VarLenUnicode;

/// An output file could not be written.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputError(pub String);

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "output error: {}", self.0)
    }
}

impl std::error::Error for OutputError {}

fn err(context: &str) -> impl Fn(hdf5::Error) -> OutputError + '_ {
    move |e| OutputError(format!("{context}: {e}"))
}

fn text(s: &str) -> VarLenUnicode {
    // Interior NULs cannot be stored in an HDF5 C string.
    VarLenUnicode::from_str(&s.replace('\0', " ")).unwrap_or_default()
}

/// One snapshot of the particles (N records each; vectors as N×3).
#[derive(Debug, Clone, Copy)]
pub struct ParticleSnapshot<'a> {
    /// Identifiers.
    pub id: &'a [u64],
    /// Radii, m.
    pub radius: &'a [f64],
    /// Centre positions, m.
    pub position: &'a [[f64; 3]],
    /// Velocities, m/s.
    pub velocity: &'a [[f64; 3]],
    /// Angular velocities, rad/s.
    pub angular_velocity: &'a [[f64; 3]],
    /// Hydrodynamic forces, N: the load the particles received for the step (with the
    /// parallel scheme the fluid's load of the step before, without its lag correction).
    pub force_hydro: &'a [[f64; 3]],
    /// Hydrodynamic torques, N m.
    pub torque_hydro: &'a [[f64; 3]],
}

/// One scalar field on the grid, stored as (nz, ny, nx) in C order, i.e.
/// flat index `i + nx * (j + ny * k)`.
#[derive(Debug, Clone, Copy)]
pub struct Field<'a> {
    /// Dataset name (`u`, `v`, `w`, `p`).
    pub name: &'a str,
    /// Values, flat.
    pub data: &'a [f64],
    /// nx, ny, nz of this field's storage.
    pub shape: [usize; 3],
    /// Position of element (0, 0, 0), m (staggered locations differ per component).
    pub origin: [f64; 3],
    /// Grid spacing, m.
    pub spacing: [f64; 3],
}

/// The unit of a dataset by its name, as its `units` attribute states it (UDUNITS
/// spelling; "1" for a dimensionless number). Every dataset this module writes has one:
/// a name not listed here is refused when written, so a new dataset cannot go out
/// without its unit.
pub fn units_of(name: &str) -> Option<&'static str> {
    Some(match name {
        "time" => "s",
        "wall_shear_stress"
        | "wall_contact_stress"
        | "particle_stress_xy"
        | "interparticle_stress_xy"
        | "p" => "Pa",
        "relative_viscosity" | "mean_coordination_number" | "apparent_solid_fraction" | "id" => "1",
        "kinetic_energy_fluid" | "kinetic_energy_particles" => "J",
        "max_divergence" => "1/s",
        "coordination_histogram" => "particles",
        "radius" | "position" => "m",
        "velocity" | "u" | "v" | "w" => "m/s",
        "angular_velocity" => "rad/s",
        "force_hydro" => "N",
        "torque_hydro" => "N m",
        "config" => "none (TOML text)",
        _ => return None,
    })
}

/// Writes the `units` attribute of `d` (named `name`) from [`units_of`].
fn set_units(d: &hdf5::Dataset, name: &str) -> Result<(), OutputError> {
    let units = units_of(name)
        .ok_or_else(|| OutputError(format!("dataset '{name}' has no unit in units_of")))?;
    set_units_to(d, units)
}

/// Writes the `units` attribute of `d`.
fn set_units_to(d: &hdf5::Dataset, units: &str) -> Result<(), OutputError> {
    d.new_attr::<VarLenUnicode>()
        .shape(())
        .create("units")
        .and_then(|a| a.write_scalar(&text(units)))
        .map_err(err("writing a units attribute"))
}

/// The time series every `run.h5` holds (a contract: the README's Outputs).
pub const TIMESERIES: [&str; 6] = [
    "time",
    "wall_shear_stress",
    "relative_viscosity",
    "kinetic_energy_fluid",
    "kinetic_energy_particles",
    "mean_coordination_number",
];

/// Creates `out/run.h5` of a solver run alone (`dem run`, `fluid run`),
/// with `/config` and `/provenance`.
pub fn create_solo_run(
    out: &Path,
    config_toml: &str,
    program: &str,
) -> Result<H5Writer, OutputError> {
    std::fs::create_dir_all(out)
        .map_err(|e| OutputError(format!("cannot create {}: {e}", out.display())))?;
    let h5 = H5Writer::create(&out.join("run.h5"))?;
    h5.write_config(config_toml)?;
    h5.write_provenance(program)?;
    Ok(h5)
}

/// Finishes a solver run alone: writes `time` and the named `series` (the
/// contract series a solver does not compute are written as NaN, so every
/// `run.h5` has the same layout), closes the file and writes `run.xdmf`.
pub fn finish_solo_run(
    h5: H5Writer,
    out: &Path,
    time: &[f64],
    series: &[(&str, &[f64])],
) -> Result<(), OutputError> {
    let nan = vec![f64::NAN; time.len()];
    let mut all: Vec<(&str, &[f64])> = vec![("time", time)];
    for name in &TIMESERIES[1..] {
        let data = series
            .iter()
            .find(|(n, _)| n == name)
            .map_or(&nan[..], |(_, d)| *d);
        all.push((name, data));
    }
    all.extend(
        series
            .iter()
            .filter(|(n, _)| !TIMESERIES.contains(n))
            .copied(),
    );
    h5.write_timeseries(&all)?;
    h5.close()?;
    crate::xdmf::write_xdmf(out, "run.h5", "run.h5").map(|_| ())
}

/// An HDF5 file being written.
pub struct H5Writer {
    file: hdf5::File,
}

impl H5Writer {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let file = hdf5::File::create(path)
            .map_err(|e| OutputError(format!("cannot create {}: {e}", path.display())))?;
        Ok(Self { file })
    }

    /// Opens `path` of an interrupted run to go on writing it: the snapshots after step
    /// `after` (written past the checkpoint that the run resumes from) are removed, so the
    /// resumed run writes them again. A file that cannot be opened (a crash during a write
    /// can leave it damaged) is moved aside to `NAME.damaged` and started anew; the returned
    /// text says so.
    pub fn resume(path: &Path, after: u64) -> Result<(Self, Option<String>), OutputError> {
        let opened = if path.exists() {
            hdf5::File::append(path).map_err(|e| e.to_string())
        } else {
            Err("it is missing".to_owned())
        };
        let file = match opened {
            Ok(f) => f,
            Err(why) => {
                let mut aside = path.as_os_str().to_owned();
                aside.push(".damaged");
                let note = if path.exists() {
                    let _ = std::fs::rename(path, &aside);
                    format!(
                        "{} could not be reopened ({why}); moved to {} and started anew: \
                         its snapshots before the resume are in the moved file",
                        path.display(),
                        std::path::Path::new(&aside).display()
                    )
                } else {
                    format!("{} was missing ({why}); started anew", path.display())
                };
                return Ok((Self::create(path)?, Some(note)));
            }
        };
        for kind in ["particles", "fields"] {
            let Ok(g) = file.group(kind) else { continue };
            let names = g.member_names().map_err(err("listing snapshots"))?;
            for name in names {
                if name.parse::<u64>().is_ok_and(|s| s > after) {
                    g.unlink(&name).map_err(err("removing a later snapshot"))?;
                }
            }
        }
        Ok((Self { file }, None))
    }

    /// A solver's snapshot file: created anew, or with `resume_step` reopened as
    /// [`Self::resume`] does (a note about a damaged file goes to stderr, prefixed with
    /// `program`).
    pub fn create_or_resume(
        path: &Path,
        resume_step: Option<u64>,
        program: &str,
    ) -> Result<Self, String> {
        match resume_step {
            Some(step) => {
                let (h5, note) = Self::resume(path, step).map_err(|e| e.to_string())?;
                if let Some(note) = note {
                    eprintln!("{program}: {note}");
                }
                Ok(h5)
            }
            None => Self::create(path).map_err(|e| e.to_string()),
        }
    }

    /// Writes `/config`: the resolved config as TOML text.
    pub fn write_config(&self, toml_text: &str) -> Result<(), OutputError> {
        let d = self
            .file
            .new_dataset::<VarLenUnicode>()
            .shape(())
            .create("config")
            .map_err(err("writing /config"))?;
        d.write_scalar(&text(toml_text))
            .map_err(err("writing /config"))?;
        set_units(&d, "config")
    }

    /// Writes `/provenance` with string attributes: program, version, git
    /// revision (if known at build time), host, start time, command line.
    pub fn write_provenance(&self, program: &str) -> Result<(), OutputError> {
        let g = self
            .file
            .create_group("provenance")
            .map_err(err("creating /provenance"))?;
        let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default();
        let start = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        let args: Vec<String> = std::env::args().collect();
        let items = [
            ("program", program.to_owned()),
            ("version", env!("CARGO_PKG_VERSION").to_owned()),
            (
                "git_revision",
                option_env!("SLURRY_GIT_REV")
                    .unwrap_or("unknown")
                    .to_owned(),
            ),
            ("host", host.trim().to_owned()),
            ("start_time_unix_s", start.to_string()),
            ("command_line", args.join(" ")),
        ];
        for (k, v) in items {
            g.new_attr::<VarLenUnicode>()
                .shape(())
                .create(k)
                .and_then(|a| a.write_scalar(&text(&v)))
                .map_err(err("writing /provenance"))?;
        }
        Ok(())
    }

    /// Writes `/timeseries/<name>` for each named series (all of one length).
    pub fn write_timeseries(&self, series: &[(&str, &[f64])]) -> Result<(), OutputError> {
        if let Some((_, first)) = series.first()
            && let Some((name, _)) = series.iter().find(|(_, s)| s.len() != first.len())
        {
            return Err(OutputError(format!(
                "time series '{name}' differs in length from the others"
            )));
        }
        let g = self
            .file
            .create_group("timeseries")
            .map_err(err("creating /timeseries"))?;
        for (name, data) in series {
            let d = g
                .new_dataset_builder()
                .with_data(*data)
                .create(*name)
                .map_err(err("writing a time series"))?;
            set_units(&d, name)?;
        }
        Ok(())
    }

    /// Writes `/timeseries/<name>` as a 2-D dataset of `rows` (one per sample) × the width
    /// of each row (the group must exist: call [`write_timeseries`](Self::write_timeseries)
    /// first).
    pub fn write_timeseries_rows<const W: usize>(
        &self,
        name: &str,
        rows: &[[u32; W]],
    ) -> Result<(), OutputError> {
        let g = self
            .file
            .group("timeseries")
            .map_err(err("opening /timeseries"))?;
        let view = ndarray::ArrayView2::from_shape((rows.len(), W), rows.as_flattened())
            .map_err(|x| OutputError(format!("time series {name}: {x}")))?;
        let d = g
            .new_dataset_builder()
            .with_data(view)
            .create(name)
            .map_err(err("writing a time series"))?;
        set_units(&d, name)
    }

    /// Writes `/<group>/<name>` as a scalar dataset for each `(name, value)`, all in
    /// `units`.
    pub fn write_scalars(
        &self,
        group: &str,
        values: &[(&str, f64)],
        units: &str,
    ) -> Result<(), OutputError> {
        let g = self
            .file
            .create_group(group)
            .map_err(err("creating a group of scalars"))?;
        for (name, v) in values {
            let d = g
                .new_dataset::<f64>()
                .shape(())
                .create(*name)
                .map_err(err("writing a scalar"))?;
            d.write_scalar(v).map_err(err("writing a scalar"))?;
            set_units_to(&d, units)?;
        }
        Ok(())
    }

    fn step_group(&self, kind: &str, step: u64, time: f64) -> Result<hdf5::Group, OutputError> {
        let parent = match self.file.group(kind) {
            Ok(g) => g,
            Err(_) => self
                .file
                .create_group(kind)
                .map_err(err("creating a snapshot group"))?,
        };
        let g = parent
            .create_group(&format!("{step:08}"))
            .map_err(err("creating a snapshot group"))?;
        g.new_attr::<f64>()
            .shape(())
            .create("time")
            .and_then(|a| a.write_scalar(&time))
            .map_err(err("writing the snapshot time"))?;
        Ok(g)
    }

    /// Writes `/particles/<step>/...` (step zero-padded to 8 digits).
    pub fn write_particles(
        &self,
        step: u64,
        time: f64,
        p: &ParticleSnapshot<'_>,
    ) -> Result<(), OutputError> {
        let g = self.step_group("particles", step, time)?;
        let e = err("writing a particle snapshot");
        let d = g
            .new_dataset_builder()
            .with_data(p.id)
            .create("id")
            .map_err(&e)?;
        set_units(&d, "id")?;
        let d = g
            .new_dataset_builder()
            .with_data(p.radius)
            .create("radius")
            .map_err(&e)?;
        set_units(&d, "radius")?;
        for (name, v) in [
            ("position", p.position),
            ("velocity", p.velocity),
            ("angular_velocity", p.angular_velocity),
            ("force_hydro", p.force_hydro),
            ("torque_hydro", p.torque_hydro),
        ] {
            let view = ndarray::ArrayView2::from_shape((v.len(), 3), v.as_flattened())
                .map_err(|x| OutputError(format!("particle array {name}: {x}")))?;
            let d = g
                .new_dataset_builder()
                .with_data(view)
                .create(name)
                .map_err(&e)?;
            set_units(&d, name)?;
        }
        // On disk before the run goes on: a crash later leaves the file readable.
        self.file
            .flush()
            .map_err(err("flushing a particle snapshot"))
    }

    /// Writes `/fields/<step>/<name>` for each field, with attributes `origin`
    /// and `spacing` (m) on each dataset.
    pub fn write_fields(
        &self,
        step: u64,
        time: f64,
        fields: &[Field<'_>],
    ) -> Result<(), OutputError> {
        let g = self.step_group("fields", step, time)?;
        let e = err("writing a field snapshot");
        for f in fields {
            let [nx, ny, nz] = f.shape;
            let view = ndarray::ArrayView3::from_shape((nz, ny, nx), f.data)
                .map_err(|x| OutputError(format!("field {}: {x}", f.name)))?;
            let d = g
                .new_dataset_builder()
                .with_data(view)
                .create(f.name)
                .map_err(&e)?;
            for (k, v) in [("origin", f.origin), ("spacing", f.spacing)] {
                d.new_attr::<f64>()
                    .shape(3)
                    .create(k)
                    .and_then(|a| a.write_raw(&v[..]))
                    .map_err(&e)?;
            }
            set_units(&d, f.name)?;
            d.new_attr::<VarLenUnicode>()
                .shape(())
                .create("array_order")
                .and_then(|a| a.write_scalar(&text("(z, y, x): C order, x fastest")))
                .map_err(&e)?;
        }
        self.file.flush().map_err(err("flushing a field snapshot"))
    }

    /// Writes `/fields/<step>/<name>`, a vector per cell stored (nz, ny, nx, 3), with
    /// `origin` and `spacing` (m) attributes, into the snapshot group [`Self::write_fields`]
    /// made for `step`.
    pub fn write_field_vectors(
        &self,
        step: u64,
        name: &str,
        data: &[[f64; 3]],
        shape: [usize; 3],
        origin: [f64; 3],
        spacing: [f64; 3],
    ) -> Result<(), OutputError> {
        let e = err("writing a vector field");
        let g = self.file.group(&format!("fields/{step:08}")).map_err(&e)?;
        let [nx, ny, nz] = shape;
        let view = ndarray::ArrayView4::from_shape((nz, ny, nx, 3), data.as_flattened())
            .map_err(|x| OutputError(format!("vector field {name}: {x}")))?;
        let d = g
            .new_dataset_builder()
            .with_data(view)
            .create(name)
            .map_err(&e)?;
        for (k, v) in [("origin", origin), ("spacing", spacing)] {
            d.new_attr::<f64>()
                .shape(3)
                .create(k)
                .and_then(|a| a.write_raw(&v[..]))
                .map_err(&e)?;
        }
        set_units(&d, name)?;
        d.new_attr::<VarLenUnicode>()
            .shape(())
            .create("array_order")
            .and_then(|a| a.write_scalar(&text("(z, y, x, component): C order, x fastest")))
            .map_err(&e)?;
        self.file.flush().map_err(err("flushing a vector field"))
    }

    /// Makes `/<name>` an external link to `/<name>` of `file` (a path
    /// relative to this file's folder).
    pub fn link_external(&self, name: &str, file: &str) -> Result<(), OutputError> {
        self.file
            .link_external(file, &format!("/{name}"), name)
            .map_err(err("creating an external link"))
    }

    /// Flushes and closes the file.
    pub fn close(self) -> Result<(), OutputError> {
        self.file.flush().map_err(err("flushing"))?;
        self.file.close().map_err(err("closing"))
    }
}
