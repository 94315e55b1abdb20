//! The model of a trajectory CSV, in a sidecar file beside it.
//!
//! `simulate`, `plan`, `track`, `inverse` and `optimize -o run.csv` also write
//! `run.csv.model.toml`: the model file (every value written out) of the arm that moved, so
//! that `plot` and `animate` know the arm without `--model`. The CSV itself stays plain (a
//! header and numbers), readable by pandas' `read_csv` and NumPy's `genfromtxt` with their
//! default options. The sidecar is written to a temporary file in the same directory and
//! renamed, so a reader never sees half of it.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use armdyn_model::Model;

use crate::failure::Failure;

/// The sidecar of `csv`: its path with `.model.toml` appended (`run.csv.model.toml`).
pub fn path_for(csv: &Path) -> PathBuf {
    let mut name = csv.as_os_str().to_owned();
    name.push(".model.toml");
    PathBuf::from(name)
}

/// The sidecar of `csv`, if there is one.
pub fn find(csv: &Path) -> Option<PathBuf> {
    let path = path_for(csv);
    path.is_file().then_some(path)
}

/// Writes the sidecar of `csv` holding `model`, atomically (temporary file, then rename).
///
/// # Errors
/// A failure naming the sidecar when it cannot be written.
pub fn write(csv: &Path, model: &Model, command: &str) -> Result<(), Failure> {
    let path = path_for(csv);
    let file_name = csv
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let text = format!(
        "# The model of {file_name}, written by `armdyn {command}`: `armdyn plot` and \
         `armdyn animate` read it\n# when they are given {file_name} without --model.\n{}",
        model.to_toml_string()
    );
    let mut temporary = path.as_os_str().to_owned();
    temporary.push(format!(".{}.tmp", std::process::id()));
    let temporary = PathBuf::from(temporary);
    let failed = |e: std::io::Error| {
        let _ = std::fs::remove_file(&temporary);
        Failure::failed(format!("cannot write {}: {e}", path.display()))
    };
    std::fs::write(&temporary, text).map_err(failed)?;
    std::fs::rename(&temporary, &path).map_err(failed)
}

/// What identifies one write of a file: its modification time and length (`None` when there
/// is no file).
pub type Stamp = Option<(Option<SystemTime>, u64)>;

/// The [`Stamp`] of `path` now.
pub fn stamp(path: Option<&Path>) -> Stamp {
    let m = std::fs::metadata(path?).ok()?;
    Some((m.modified().ok(), m.len()))
}

/// After a run that asked to write `output`, whose [`Stamp`] was `before` the run: writes the
/// sidecar when this run wrote the CSV (also a failed run that wrote the rows before its
/// failure), and passes the run's result on.
pub fn record<T>(
    output: Option<&Path>,
    model: &Model,
    command: &str,
    before: Stamp,
    result: Result<T, Failure>,
) -> Result<T, Failure> {
    let Some(csv) = output else {
        return result;
    };
    let after = stamp(Some(csv));
    if after.is_none() || after == before {
        return result;
    }
    match (write(csv, model, command), result) {
        (Err(e), Ok(_)) => Err(e),
        (_, result) => result,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sidecar_holds_the_model_and_reads_back_equal() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("run.csv");
        std::fs::write(&csv, "t,q1\n0,0\n").unwrap();
        let mut model = crate::shipped::load("two_link").unwrap();
        model.links[1].mass = 1.75;
        write(&csv, &model, "simulate").unwrap();
        let path = find(&csv).unwrap();
        assert_eq!(path, dir.path().join("run.csv.model.toml"));
        let back = Model::from_file(&path).unwrap();
        assert_eq!(back, model);
        // No temporary file is left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }
}
