//! Checkpoints: the state of all three roles at the end of one macro step, written so
//! that a crash at any moment leaves the last complete checkpoint readable.
//!
//! Layout in the run folder `DIR`:
//!
//! ```text
//! DIR/checkpoints/step-00001200/dem.h5      particle solver state
//! DIR/checkpoints/step-00001200/fluid.h5    fluid solver state
//! DIR/checkpoints/step-00001200/coupler.h5  the coupler's record so far
//! DIR/checkpoints/latest                    "step-00001200": the last complete one
//! ```
//!
//! Each file is written as `NAME.tmp`, synced, then renamed (atomic on POSIX). The coupler
//! asks both solvers for their files, writes its own last, and only then replaces
//! `latest` (again write, sync, rename). A checkpoint folder that `latest` does not name is
//! incomplete or superseded, and is removed at the next commit. So a kill at any moment
//! leaves `latest` naming a folder with all three files.
//!
//! The files are HDF5 with one dataset per state array under its own name (inspectable with
//! `h5dump`); [`StateWriter`] and [`StateReader`] check names, lengths and the format
//! version, so a wrong or damaged file is an error that names the file and the dataset.

use std::path::{Path, PathBuf};

/// Version of the state files' layout; a file of another version is refused.
pub const STATE_VERSION: u64 = 1;

/// A checkpoint could not be written or read.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointError(pub String);

impl std::fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "checkpoint: {}", self.0)
    }
}

impl std::error::Error for CheckpointError {}

impl From<CheckpointError> for String {
    fn from(e: CheckpointError) -> Self {
        e.to_string()
    }
}

/// `DIR/checkpoints`.
pub fn root(out: &Path) -> PathBuf {
    out.join("checkpoints")
}

/// The folder of the checkpoint at macro step `step`.
pub fn step_dir(out: &Path, step: u64) -> PathBuf {
    root(out).join(format!("step-{step:08}"))
}

/// The last complete checkpoint of run folder `out`: its step and folder (None if there is
/// none).
pub fn latest(out: &Path) -> Result<Option<(u64, PathBuf)>, CheckpointError> {
    let file = root(out).join("latest");
    let text = match std::fs::read_to_string(&file) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(CheckpointError(format!(
                "cannot read {}: {e}",
                file.display()
            )));
        }
    };
    let name = text.trim();
    let step = name
        .strip_prefix("step-")
        .and_then(|s| s.parse::<u64>().ok())
        .ok_or_else(|| {
            CheckpointError(format!(
                "{} holds '{name}', not a checkpoint name like step-00001200",
                file.display()
            ))
        })?;
    let dir = root(out).join(name);
    if !dir.is_dir() {
        return Err(CheckpointError(format!(
            "{} names {name}, but {} is missing",
            file.display(),
            dir.display()
        )));
    }
    Ok(Some((step, dir)))
}

/// Writes `bytes` to `path` atomically: `path.tmp`, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let tmp = tmp_path(path);
    let fail = |what: &str, e: std::io::Error| {
        CheckpointError(format!("cannot {what} {}: {e}", tmp.display()))
    };
    std::fs::write(&tmp, bytes).map_err(|e| fail("write", e))?;
    sync_file(&tmp).map_err(|e| fail("sync", e))?;
    rename(&tmp, path)
}

fn tmp_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".tmp");
    PathBuf::from(s)
}

fn sync_file(path: &Path) -> std::io::Result<()> {
    std::fs::File::open(path)?.sync_all()
}

fn rename(from: &Path, to: &Path) -> Result<(), CheckpointError> {
    std::fs::rename(from, to).map_err(|e| {
        CheckpointError(format!(
            "cannot rename {} to {}: {e}",
            from.display(),
            to.display()
        ))
    })?;
    // The rename itself is durable once the folder is synced.
    if let Some(dir) = to.parent() {
        let _ = sync_file(dir);
    }
    Ok(())
}

/// Makes the checkpoint at `step` the latest (its folder must hold all three files) and
/// removes every other checkpoint folder.
pub fn commit(out: &Path, step: u64) -> Result<(), CheckpointError> {
    let dir = step_dir(out, step);
    for role in ["dem", "fluid", "coupler"] {
        let f = dir.join(format!("{role}.h5"));
        if !f.is_file() {
            return Err(CheckpointError(format!(
                "cannot commit step {step}: {} is missing",
                f.display()
            )));
        }
    }
    let name = format!("step-{step:08}");
    write_atomic(&root(out).join("latest"), format!("{name}\n").as_bytes())?;
    remove_others(out, &name);
    Ok(())
}

/// Removes the checkpoint folders other than `keep` (superseded or incomplete).
fn remove_others(out: &Path, keep: &str) {
    let Ok(entries) = std::fs::read_dir(root(out)) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("step-") && name != keep && e.path().is_dir() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Creates the folder of the checkpoint at `step` (empty: a half-written folder of an
/// earlier attempt is cleared).
pub fn prepare(out: &Path, step: u64) -> Result<PathBuf, CheckpointError> {
    let dir = step_dir(out, step);
    if dir.exists() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    std::fs::create_dir_all(&dir)
        .map_err(|e| CheckpointError(format!("cannot create {}: {e}", dir.display())))?;
    Ok(dir)
}

fn h5err<'a>(file: &'a Path, what: &'a str) -> impl Fn(hdf5::Error) -> CheckpointError + 'a {
    move |e| CheckpointError(format!("{} ({what}): {e}", file.display()))
}

/// Writes one role's state file: `DIR/ROLE.h5.tmp`, renamed to `DIR/ROLE.h5` by
/// [`StateWriter::commit`].
#[derive(Debug)]
pub struct StateWriter {
    file: hdf5::File,
    tmp: PathBuf,
    path: PathBuf,
}

impl StateWriter {
    /// Starts `dir/ROLE.h5` for role `role` at macro step `step`.
    pub fn create(dir: &Path, role: &str, step: u64) -> Result<Self, CheckpointError> {
        let path = dir.join(format!("{role}.h5"));
        let tmp = tmp_path(&path);
        let file = hdf5::File::create(&tmp).map_err(h5err(&tmp, "creating"))?;
        let w = Self { file, tmp, path };
        w.u64("state_version", STATE_VERSION)?;
        w.u64("step", step)?;
        w.text("role", role)?;
        Ok(w)
    }

    /// A scalar.
    pub fn f64(&self, name: &str, v: f64) -> Result<(), CheckpointError> {
        self.f64s(name, &[v])
    }

    /// A scalar.
    pub fn u64(&self, name: &str, v: u64) -> Result<(), CheckpointError> {
        self.u64s(name, &[v])
    }

    /// A 1-D array.
    pub fn f64s(&self, name: &str, v: &[f64]) -> Result<(), CheckpointError> {
        self.array(name, v)
    }

    /// A 1-D array.
    pub fn u64s(&self, name: &str, v: &[u64]) -> Result<(), CheckpointError> {
        self.array(name, v)
    }

    /// A 1-D array.
    pub fn u32s(&self, name: &str, v: &[u32]) -> Result<(), CheckpointError> {
        self.array(name, v)
    }

    /// Indices (stored as u64).
    pub fn usizes(&self, name: &str, v: &[usize]) -> Result<(), CheckpointError> {
        let w: Vec<u64> = v.iter().map(|&x| x as u64).collect();
        self.u64s(name, &w)
    }

    /// Rows of vectors, flattened (`rows × W` values).
    pub fn rows<const W: usize>(&self, name: &str, v: &[[f64; W]]) -> Result<(), CheckpointError> {
        self.f64s(name, v.as_flattened())
    }

    /// Rows of counts, flattened.
    pub fn count_rows<const W: usize>(
        &self,
        name: &str,
        v: &[[u32; W]],
    ) -> Result<(), CheckpointError> {
        self.u32s(name, v.as_flattened())
    }

    /// A text (config, role name), as its UTF-8 bytes.
    pub fn text(&self, name: &str, s: &str) -> Result<(), CheckpointError> {
        self.array(name, s.as_bytes())
    }

    fn array<T: hdf5::H5Type>(&self, name: &str, v: &[T]) -> Result<(), CheckpointError> {
        self.file
            .new_dataset_builder()
            .with_data(v)
            .create(name)
            .map(|_| ())
            .map_err(h5err(&self.tmp, name))
    }

    /// Closes, syncs and renames the file into place.
    pub fn commit(self) -> Result<PathBuf, CheckpointError> {
        self.file.flush().map_err(h5err(&self.tmp, "flushing"))?;
        let Self { file, tmp, path } = self;
        file.close().map_err(h5err(&tmp, "closing"))?;
        sync_file(&tmp)
            .map_err(|e| CheckpointError(format!("cannot sync {}: {e}", tmp.display())))?;
        rename(&tmp, &path)?;
        Ok(path)
    }
}

/// Reads one role's state file written by [`StateWriter`].
#[derive(Debug)]
pub struct StateReader {
    file: hdf5::File,
    path: PathBuf,
}

impl StateReader {
    /// Opens `dir/ROLE.h5` and checks its version, role and step.
    pub fn open(dir: &Path, role: &str, step: u64) -> Result<Self, CheckpointError> {
        let path = dir.join(format!("{role}.h5"));
        let file = hdf5::File::open(&path).map_err(h5err(&path, "opening"))?;
        let r = Self { file, path };
        let version = r.u64("state_version")?;
        if version != STATE_VERSION {
            return Err(CheckpointError(format!(
                "{} has state version {version}; this program reads version {STATE_VERSION}",
                r.path.display()
            )));
        }
        let (s, who) = (r.u64("step")?, r.text("role")?);
        if s != step || who != role {
            return Err(CheckpointError(format!(
                "{} is the {who} state of step {s}; expected the {role} state of step {step}",
                r.path.display()
            )));
        }
        Ok(r)
    }

    fn read<T: hdf5::H5Type>(&self, name: &str) -> Result<Vec<T>, CheckpointError> {
        self.file
            .dataset(name)
            .and_then(|d| d.read_raw::<T>())
            .map_err(h5err(&self.path, name))
    }

    fn exact<T>(&self, name: &str, v: Vec<T>, len: usize) -> Result<Vec<T>, CheckpointError> {
        if v.len() != len {
            return Err(CheckpointError(format!(
                "{}: dataset '{name}' has {} values, the run needs {len}",
                self.path.display(),
                v.len()
            )));
        }
        Ok(v)
    }

    /// A scalar.
    pub fn f64(&self, name: &str) -> Result<f64, CheckpointError> {
        Ok(self.f64s(name, 1)?[0])
    }

    /// A scalar.
    pub fn u64(&self, name: &str) -> Result<u64, CheckpointError> {
        Ok(self.u64s(name, Some(1))?[0])
    }

    /// A 1-D array of exactly `len` values.
    pub fn f64s(&self, name: &str, len: usize) -> Result<Vec<f64>, CheckpointError> {
        let v = self.read::<f64>(name)?;
        self.exact(name, v, len)
    }

    /// A 1-D array of any length (the run's time series).
    pub fn f64s_any(&self, name: &str) -> Result<Vec<f64>, CheckpointError> {
        self.read::<f64>(name)
    }

    /// A 1-D array, of exactly `len` values if given.
    pub fn u64s(&self, name: &str, len: Option<usize>) -> Result<Vec<u64>, CheckpointError> {
        let v = self.read::<u64>(name)?;
        match len {
            Some(n) => self.exact(name, v, n),
            None => Ok(v),
        }
    }

    /// A 1-D array of exactly `len` values.
    pub fn u32s(&self, name: &str, len: usize) -> Result<Vec<u32>, CheckpointError> {
        let v = self.read::<u32>(name)?;
        self.exact(name, v, len)
    }

    /// Indices, any length.
    pub fn usizes(&self, name: &str) -> Result<Vec<usize>, CheckpointError> {
        Ok(self
            .u64s(name, None)?
            .into_iter()
            .map(|x| x as usize)
            .collect())
    }

    /// Whether the file holds a dataset `name` (for datasets added after a format's first
    /// version, read only where present).
    pub fn has(&self, name: &str) -> bool {
        self.file.link_exists(name)
    }

    /// Rows of vectors; `rows` if given, else as many as stored.
    pub fn rows<const W: usize>(
        &self,
        name: &str,
        rows: Option<usize>,
    ) -> Result<Vec<[f64; W]>, CheckpointError> {
        let v = self.read::<f64>(name)?;
        if v.len() % W != 0 || rows.is_some_and(|n| n * W != v.len()) {
            return Err(CheckpointError(format!(
                "{}: dataset '{name}' has {} values, not {} rows of {W}",
                self.path.display(),
                v.len(),
                rows.map_or("whole".into(), |n| n.to_string())
            )));
        }
        Ok(v.chunks_exact(W)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect())
    }

    /// Rows of counts, as many as stored.
    pub fn count_rows<const W: usize>(&self, name: &str) -> Result<Vec<[u32; W]>, CheckpointError> {
        let v = self.read::<u32>(name)?;
        if v.len() % W != 0 {
            return Err(CheckpointError(format!(
                "{}: dataset '{name}' has {} values, not rows of {W}",
                self.path.display(),
                v.len()
            )));
        }
        Ok(v.chunks_exact(W)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect())
    }

    /// A text.
    pub fn text(&self, name: &str) -> Result<String, CheckpointError> {
        let bytes = self.read::<u8>(name)?;
        String::from_utf8(bytes).map_err(|_| {
            CheckpointError(format!(
                "{}: dataset '{name}' is not UTF-8 text",
                self.path.display()
            ))
        })
    }
}

/// Writes a fluid solver's published loads (force, N, and torque, N m, per particle) into
/// its checkpoint, as `load_force` and `load_torque`: a resumed fluid publishes the same
/// loads of the checkpoint's step, which the parallel scheme's particle step reads next
/// (docs/protocol.md, Hello). Nothing is written without particles.
pub fn write_loads(
    w: &StateWriter,
    force: &[[f64; 3]],
    torque: &[[f64; 3]],
) -> Result<(), CheckpointError> {
    if force.is_empty() {
        return Ok(());
    }
    w.rows("load_force", force)?;
    w.rows("load_torque", torque)
}

/// The loads written by [`write_loads`] for `n` particles; `None` in a checkpoint without
/// them (no particles, or written before they were kept: a serial run, which does not read
/// them).
pub fn read_loads(r: &StateReader, n: usize) -> Result<Option<Loads>, CheckpointError> {
    if n == 0 || !r.has("load_force") {
        return Ok(None);
    }
    Ok(Some((
        r.rows("load_force", Some(n))?,
        r.rows("load_torque", Some(n))?,
    )))
}

/// Force (N) and torque (N m) per particle.
pub type Loads = (Vec<[f64; 3]>, Vec<[f64; 3]>);

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("slurry-ckpt-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn state_round_trips_bitwise_and_checks_names_and_lengths() {
        let dir = scratch("roundtrip");
        let w = StateWriter::create(&dir, "fluid", 7).unwrap();
        let x = [1.0, -0.0, f64::MIN_POSITIVE, 1e300, std::f64::consts::PI];
        w.f64s("x", &x).unwrap();
        w.rows("r", &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]).unwrap();
        w.usizes("i", &[0, 3, 9]).unwrap();
        w.text("cfg", "a = 1\n").unwrap();
        assert!(!dir.join("fluid.h5").exists(), "visible only after commit");
        w.commit().unwrap();
        let r = StateReader::open(&dir, "fluid", 7).unwrap();
        let back = r.f64s("x", 5).unwrap();
        assert!(back.iter().zip(&x).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(r.rows::<3>("r", Some(2)).unwrap()[1], [4.0, 5.0, 6.0]);
        assert_eq!(r.usizes("i").unwrap(), vec![0, 3, 9]);
        assert_eq!(r.text("cfg").unwrap(), "a = 1\n");
        let e = r.f64s("x", 4).unwrap_err().0;
        assert!(e.contains("'x'") && e.contains("5 values"), "{e}");
        assert!(r.f64s("nope", 1).unwrap_err().0.contains("nope"));
        // Another step or role is refused.
        assert!(
            StateReader::open(&dir, "fluid", 8)
                .unwrap_err()
                .0
                .contains("step 7")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The fluid's loads round-trip; a checkpoint without them (no particles, or written
    /// before they were kept) reads as `None`, and rows of another count are refused.
    #[test]
    fn loads_round_trip_and_are_optional() {
        let dir = scratch("loads");
        let (f, t) = ([[1.0, -2.0, 3e-12]], [[0.0, -0.0, 5e-19]]);
        let w = StateWriter::create(&dir, "fluid", 3).unwrap();
        write_loads(&w, &f, &t).unwrap();
        w.commit().unwrap();
        let r = StateReader::open(&dir, "fluid", 3).unwrap();
        let (fb, tb) = read_loads(&r, 1).unwrap().expect("the loads were written");
        let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!((bits(&fb), bits(&tb)), (bits(&f), bits(&t)));
        assert!(read_loads(&r, 2).is_err());
        let old = scratch("loads_absent");
        let w = StateWriter::create(&old, "fluid", 3).unwrap();
        write_loads(&w, &[], &[]).unwrap();
        w.commit().unwrap();
        let r = StateReader::open(&old, "fluid", 3).unwrap();
        assert!(!r.has("load_force"));
        assert!(read_loads(&r, 1).unwrap().is_none());
    }

    #[test]
    fn latest_names_only_complete_checkpoints() {
        let out = scratch("latest");
        assert_eq!(latest(&out).unwrap(), None);
        for step in [10, 20] {
            let dir = prepare(&out, step).unwrap();
            for role in ["dem", "fluid", "coupler"] {
                StateWriter::create(&dir, role, step)
                    .unwrap()
                    .commit()
                    .unwrap();
            }
        }
        commit(&out, 10).unwrap();
        // Step 20 exists but was not committed: it is removed by the commit of 10.
        assert_eq!(latest(&out).unwrap(), Some((10, step_dir(&out, 10))));
        assert!(!step_dir(&out, 20).exists());
        // An incomplete checkpoint cannot be committed; the latest stays.
        let dir = prepare(&out, 30).unwrap();
        StateWriter::create(&dir, "dem", 30)
            .unwrap()
            .commit()
            .unwrap();
        let e = commit(&out, 30).unwrap_err().0;
        assert!(e.contains("fluid.h5"), "{e}");
        assert_eq!(latest(&out).unwrap().unwrap().0, 10);
        let _ = std::fs::remove_dir_all(&out);
    }
}
