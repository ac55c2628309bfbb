//! The output folder of `slurry run` and `slurry sweep`: never written into while it holds
//! results. A folder slurry writes carries a marker file naming what it holds; a folder
//! with results is refused (exit 2) unless `--overwrite` replaces all of it, and
//! `--overwrite` still refuses a non-empty folder slurry did not write.

use std::path::Path;

/// What a folder slurry writes holds: its marker file's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// One run (`slurry run`).
    Run,
    /// A sweep of runs (`slurry sweep`).
    Sweep,
}

impl Kind {
    fn marker(self) -> &'static str {
        match self {
            Self::Run => ".slurry-run",
            Self::Sweep => ".slurry-sweep",
        }
    }

    fn command(self) -> &'static str {
        match self {
            Self::Run => "slurry run",
            Self::Sweep => "slurry sweep",
        }
    }
}

/// Whether `dir` was written by slurry: it carries a marker, or (written before markers)
/// it holds a run's `summary.json` or `config.toml`, or a sweep's `sweep.csv`.
fn written_by_slurry(dir: &Path) -> bool {
    [
        Kind::Run.marker(),
        Kind::Sweep.marker(),
        "summary.json",
        "config.toml",
        "sweep.csv",
    ]
    .iter()
    .any(|f| dir.join(f).exists())
}

/// Whether a new run or sweep may write into `out`: a missing or empty folder may be
/// used; a folder slurry wrote only with `overwrite`; a non-empty folder slurry did not
/// write never. Changes nothing (what `slurry check --out` reports). The error says what
/// to do (exit 2).
pub fn admissible(out: &Path, kind: Kind, overwrite: bool) -> Result<(), String> {
    let entries: Vec<_> = match std::fs::read_dir(out) {
        Ok(rd) => rd.filter_map(Result::ok).map(|e| e.file_name()).collect(),
        Err(_) if out.exists() && !out.is_dir() => {
            return Err(format!(
                "the output folder {} is a file, not a folder: choose another --out",
                out.display()
            ));
        }
        Err(_) => Vec::new(),
    };
    if entries.is_empty() {
        return Ok(());
    }
    let show = out.display();
    if !written_by_slurry(out) {
        let first = entries[0].to_string_lossy().into_owned();
        return Err(format!(
            "the output folder {show} is not empty and slurry did not write it (it holds \
             {first}, ...): choose another --out, or empty it yourself"
        ));
    }
    if !overwrite {
        return Err(match kind {
            Kind::Run => format!(
                "the output folder {show} holds the results of an earlier run: give \
                 --overwrite to replace them, `slurry run --resume {show}` to continue an \
                 interrupted run, or another --out"
            ),
            Kind::Sweep => format!(
                "the output folder {show} holds the results of an earlier run or sweep: \
                 give --overwrite to replace them, --resume (with the sweep's own \
                 arguments) to continue an interrupted sweep, or another --out"
            ),
        });
    }
    Ok(())
}

/// Whether `dir` holds a sweep slurry wrote: its marker, or (written before markers) its
/// `sweep.csv`.
pub fn is_sweep(dir: &Path) -> bool {
    dir.join(Kind::Sweep.marker()).is_file() || dir.join("sweep.csv").is_file()
}

/// Makes `out` ready for a new `kind` of output: refused as [`admissible`] says, a folder
/// slurry wrote emptied first (with `overwrite`), created if missing. Then writes the
/// marker and checks the folder is writable. The error says what to do (exit 2).
pub fn prepare(out: &Path, kind: Kind, overwrite: bool) -> Result<(), String> {
    admissible(out, kind, overwrite)?;
    if std::fs::read_dir(out).is_ok_and(|mut rd| rd.next().is_some()) {
        std::fs::remove_dir_all(out)
            .map_err(|e| format!("cannot remove the old results in {}: {e}", out.display()))?;
    }
    std::fs::create_dir_all(out)
        .map_err(|e| format!("cannot create the output folder {}: {e}", out.display()))?;
    std::fs::write(
        out.join(kind.marker()),
        format!("written by {}\n", kind.command()),
    )
    .map_err(|e| format!("the output folder {} is not writable: {e}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("slurry-out-dir-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_new_or_empty_folder_is_used_and_marked() {
        let d = scratch("new");
        prepare(&d, Kind::Run, false).unwrap();
        assert!(d.join(".slurry-run").exists());
        let e = scratch("empty");
        std::fs::create_dir_all(&e).unwrap();
        prepare(&e, Kind::Sweep, false).unwrap();
        assert!(e.join(".slurry-sweep").exists());
        let _ = std::fs::remove_dir_all(d);
        let _ = std::fs::remove_dir_all(e);
    }

    #[test]
    fn results_are_refused_and_replaced_whole_only_with_overwrite() {
        let d = scratch("results");
        prepare(&d, Kind::Run, false).unwrap();
        std::fs::write(d.join("summary.json"), "{}").unwrap();
        std::fs::create_dir_all(d.join("checkpoints/step-00000010")).unwrap();
        let e = prepare(&d, Kind::Run, false).unwrap_err();
        assert!(e.contains("--overwrite") && e.contains("--resume"), "{e}");
        assert!(d.join("summary.json").exists());
        let e = prepare(&d, Kind::Sweep, false).unwrap_err();
        assert!(
            e.contains("--resume (with the sweep's own arguments)"),
            "{e}"
        );
        prepare(&d, Kind::Run, true).unwrap();
        assert!(!d.join("summary.json").exists() && !d.join("checkpoints").exists());
        assert!(d.join(".slurry-run").exists());
        let _ = std::fs::remove_dir_all(d);
    }

    #[test]
    fn a_folder_slurry_did_not_write_is_refused_even_with_overwrite() {
        let d = scratch("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("thesis.tex"), "precious").unwrap();
        for overwrite in [false, true] {
            let e = prepare(&d, Kind::Run, overwrite).unwrap_err();
            assert!(e.contains("slurry did not write it"), "{e}");
        }
        assert!(d.join("thesis.tex").exists());
        let _ = std::fs::remove_dir_all(d);
    }
}
