//! Where commands write, checked before any work starts and written so that nothing is
//! half-written or silently lost:
//!
//! * an output file is checked first ([`check_file`]: extension, parent directory exists and
//!   takes new files, not a directory), then written to a temporary file beside it that is
//!   renamed over it only when complete ([`write_file`], [`write_via_path`]): an interrupted
//!   or failed run leaves the target as it was;
//! * standard output is checked to be open ([`check_stdout`]): Rust's standard library
//!   silently drops writes to a closed standard output (`armdyn … >&-`), which would end the
//!   run successfully with the data lost.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::failure::Failure;

static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Records whether standard output is closed before Rust's runtime starts: the runtime
/// points a closed descriptor 0, 1 or 2 at `/dev/null` before `main` runs, so
/// [`guard_closed_stdout`] alone would find descriptor 1 open. Functions in the ELF
/// `.init_array` section run before the runtime's initialization.
#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".init_array")]
static RECORD_CLOSED_STDOUT: extern "C" fn() = {
    extern "C" fn record() {
        // SAFETY: `fcntl(F_GETFD)` only queries descriptor 1.
        if unsafe { libc::fcntl(1, libc::F_GETFD) } == -1 {
            STDOUT_CLOSED.store(true, Ordering::SeqCst);
        }
    }
    record
};

/// Called first thing in `main`: if standard output is still closed (where the runtime did
/// not reopen it), points descriptor 1 at `/dev/null` (so that no file opened later takes its
/// number and receives what is meant for standard output) and remembers that output there is
/// lost.
#[cfg(unix)]
pub fn guard_closed_stdout() {
    // SAFETY: `fcntl(F_GETFD)` only queries descriptor 1; `open` and `dup2` act on the
    // process's own descriptor table before any other thread exists.
    unsafe {
        if libc::fcntl(1, libc::F_GETFD) == -1 {
            STDOUT_CLOSED.store(true, Ordering::SeqCst);
            let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
            if null >= 0 && null != 1 {
                libc::dup2(null, 1);
                libc::close(null);
            }
        }
    }
}

#[cfg(not(unix))]
pub fn guard_closed_stdout() {}

/// Fails if standard output is closed; call before work whose result goes there.
pub fn check_stdout() -> Result<(), Failure> {
    if STDOUT_CLOSED.load(Ordering::SeqCst) {
        Err(Failure::failed(
            "standard output is closed, so the result would be lost: redirect it to a file \
             or a pipe (or give -o FILE where the command has it)",
        ))
    } else {
        Ok(())
    }
}

/// Checks a destination before work starts: the file (see [`check_file`]) or, for `None`,
/// standard output.
pub fn check(option: &str, path: Option<&Path>, extensions: &[&str]) -> Result<(), Failure> {
    match path {
        Some(path) => check_file(option, path, extensions),
        None => check_stdout(),
    }
}

/// The directory a file is created in (`.` for a bare file name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Checks an output file before work starts: its extension is one of `extensions` (any, if
/// empty; case-insensitive), it is not a directory, and its directory exists and a file can
/// be created there (tried with a temporary file, removed at once).
pub fn check_file(option: &str, path: &Path, extensions: &[&str]) -> Result<(), Failure> {
    let shown = path.display();
    if !extensions.is_empty() {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
            let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
            return Err(Failure::input(format!(
                "{option} {shown}: unsupported extension; expected {}",
                list.join(" or ")
            )));
        }
    }
    if path.is_dir() {
        return Err(Failure::input(format!(
            "{option} {shown}: is a directory; give a file name"
        )));
    }
    let dir = parent(path);
    if !dir.is_dir() {
        return Err(Failure::input(format!(
            "{option} {shown}: the directory {} does not exist",
            dir.display()
        )));
    }
    tempfile::Builder::new()
        .prefix(".armdyn-check-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| {
            Failure::failed(format!(
                "{option} {shown}: cannot create files in {}: {e}",
                dir.display()
            ))
        })
}

/// A temporary file beside `path`, with the same extension (some writers choose the format
/// by it).
pub fn temporary_beside(path: &Path) -> Result<tempfile::NamedTempFile, Failure> {
    let name = path
        .file_name()
        .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
    let suffix = path
        .extension()
        .map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
    let (prefix, suffix) = (format!(".{name}."), format!(".part{suffix}"));
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(&suffix);
    // Temporary files are private (mode 0600) by default; the output gets what `File::create`
    // would give a new file (0666 less the umask), or the mode of the file it replaces.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let failed = |e: io::Error| {
        Failure::failed(format!(
            "cannot create a temporary file beside {}: {e}",
            path.display()
        ))
    };
    let temp = builder.tempfile_in(parent(path)).map_err(failed)?;
    if let Ok(existing) = std::fs::metadata(path) {
        temp.as_file()
            .set_permissions(existing.permissions())
            .map_err(failed)?;
    }
    Ok(temp)
}

/// Renames the complete temporary file `temp` onto `path`.
pub fn persist(temp: tempfile::NamedTempFile, path: &Path) -> Result<(), Failure> {
    temp.persist(path)
        .map(drop)
        .map_err(|e| Failure::failed(format!("cannot write {}: {}", path.display(), e.error)))
}

/// Writes `path` atomically: `write` fills a buffered temporary file beside it, which is
/// flushed, synced and renamed onto `path` when `write` succeeds. On an error the temporary
/// file is removed and `path` is untouched.
pub fn write_file<T>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&File>) -> Result<T, Failure>,
) -> Result<T, Failure> {
    let temp = temporary_beside(path)?;
    let failed = |e: io::Error| Failure::failed(format!("cannot write {}: {e}", path.display()));
    let value = {
        let mut out = BufWriter::new(temp.as_file());
        let value = write(&mut out)?;
        out.flush().map_err(failed)?;
        value
    };
    temp.as_file().sync_all().map_err(failed)?;
    persist(temp, path)?;
    Ok(value)
}

/// Writes `path` atomically with a writer that takes a path (the plotting and animation
/// library): `write` is given the path of a temporary file beside `path`, with the same
/// extension, which is renamed onto `path` when `write` succeeds. Its error is reported with
/// `path` in place of the temporary file's.
pub fn write_via_path<T, E: std::fmt::Display>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<T, Failure> {
    let temp = temporary_beside(path)?;
    let target = path.display().to_string();
    let value = write(temp.path()).map_err(|e| {
        let text = e
            .to_string()
            .replace(&temp.path().display().to_string(), &target);
        if text.contains(&target) {
            Failure::failed(text)
        } else {
            Failure::failed(format!("{target}: {text}"))
        }
    })?;
    persist(temp, path)?;
    Ok(value)
}

/// Writes `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<(), Failure> {
    write_file(path, |out| {
        out.write_all(text.as_bytes())
            .map_err(|e| Failure::failed(format!("cannot write {}: {e}", path.display())))
    })
}

/// Writes `text` to standard output (a closed pipe ends the run quietly; any other write
/// error is a failure).
pub fn print(text: &str) -> Result<(), Failure> {
    check_stdout()?;
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(Failure::output)
}

/// Writes `text` to `path`, or to standard output for `None`.
pub fn emit(path: Option<&Path>, text: &str) -> Result<(), Failure> {
    match path {
        Some(path) => write_text(path, text),
        None => print(text),
    }
}

/// `fig.png` → `fig-speed.png`: a companion file beside `path`.
pub fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}{suffix}.{}", ext.to_string_lossy()),
        None => format!("{stem}{suffix}"),
    };
    path.with_file_name(name)
}

#[cfg(all(test, unix))]
mod tests {
    use std::os::unix::fs::PermissionsExt;

    use super::*;

    fn mode(path: &Path) -> u32 {
        std::fs::metadata(path).unwrap().permissions().mode() & 0o777
    }

    /// A written file has the mode a plain `File::create` gives (not the temporary file's
    /// private 0600), and a replaced file keeps its own.
    #[test]
    fn outputs_get_the_modes_of_ordinary_files() {
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain.csv");
        File::create(&plain).unwrap();
        let written = dir.path().join("run.csv");
        write_text(&written, "t\n0\n").unwrap();
        assert_eq!(mode(&written), mode(&plain));

        std::fs::set_permissions(&written, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_text(&written, "t\n1\n").unwrap();
        assert_eq!(mode(&written), 0o640);
        assert_eq!(std::fs::read_to_string(&written).unwrap(), "t\n1\n");

        let picture = dir.path().join("fig.svg");
        write_via_path(&picture, |temp| std::fs::write(temp, "<svg/>")).unwrap();
        assert_eq!(mode(&picture), mode(&plain));
    }
}
