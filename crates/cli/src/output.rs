//! Where commands write, checked before any work starts and written so that nothing is
//! half-written or silently lost:
//!
//! * an output path is classified first ([`target`]): `-` is standard output; symbolic links
//!   are followed; a regular file (or a missing one) is written to a temporary file beside it
//!   that is renamed over it only when complete ([`write_file`], [`write_via_path`],
//!   [`Pending`]), so an interrupted or failed run leaves the target as it was; a character
//!   device (`/dev/null`) or a FIFO is opened and written directly, nothing created beside
//!   it, and a failed write or flush (`/dev/full`) is an error; a directory, a block device
//!   or a socket is refused;
//! * an output file is checked before work starts ([`check_file`]: extension, directory
//!   exists and takes new files, device writable), and so is that no output is one of the
//!   command's inputs ([`distinct`]: the same file after links, by device and inode);
//! * temporary files are registered with [`crate::interrupt`], which removes them on SIGINT
//!   or SIGTERM;
//! * standard output is checked to be open ([`check_stdout`]): Rust's standard library
//!   silently drops writes to a closed standard output (`armdyn … >&-`), which would end the
//!   run successfully with the data lost.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::failure::Failure;
use crate::interrupt;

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

/// Where an output path leads, and so how it is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// `-`: standard output.
    Stdout,
    /// A regular file, or one that does not exist yet (symbolic links resolved to the path
    /// they lead to): written to a temporary file beside it, renamed over it when complete.
    File(PathBuf),
    /// A character device (`/dev/null`, a terminal), a FIFO or an open descriptor
    /// (`/dev/stdout`): opened and written directly; nothing is created beside it.
    Stream(PathBuf),
}

/// Whether the symbolic link `p` is an open file descriptor's (`/proc/self/fd/1`, which
/// `/dev/stdout` leads to, or `/dev/fd/N`): its content names no path to follow
/// (`pipe:[1234]`), and what it leads to is opened through it.
fn is_descriptor(p: &Path) -> bool {
    (p.starts_with("/proc") || p.starts_with("/dev/fd"))
        && p.parent().and_then(Path::file_name) == Some(std::ffi::OsStr::new("fd"))
}

/// Where the symbolic links of an output path lead.
enum Resolved {
    /// The path they lead to (also a dangling link's, to the path it names).
    Path(PathBuf),
    /// An open file descriptor ([`is_descriptor`]).
    Descriptor,
}

/// Follows the symbolic links of `path`.
fn resolve_links(path: &Path) -> io::Result<Resolved> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                if is_descriptor(&p) {
                    return Ok(Resolved::Descriptor);
                }
                let link = std::fs::read_link(&p)?;
                p = if link.is_absolute() {
                    link
                } else {
                    parent(&p).join(link)
                };
            }
            _ => return Ok(Resolved::Path(p)),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

/// What the output `path` (given with `option`) is: standard output for `-`, else the file,
/// device or FIFO it leads to after its symbolic links; an open descriptor (`/dev/stdout`,
/// `/dev/fd/3`) is written through, whatever it leads to. A directory, a block device and a
/// socket are refused.
pub fn target(option: &str, path: &Path) -> Result<Target, Failure> {
    if path.as_os_str() == "-" {
        return Ok(Target::Stdout);
    }
    let shown = path.display();
    let resolved = match resolve_links(path) {
        Ok(Resolved::Path(p)) => p,
        Ok(Resolved::Descriptor) => {
            return match std::fs::metadata(path) {
                Ok(m) if m.is_dir() => Err(Failure::input(format!(
                    "{option} {shown}: is a directory; give a file name"
                ))),
                Ok(_) => Ok(Target::Stream(path.to_path_buf())),
                Err(e) => Err(Failure::input(format!("{option} {shown}: {e}"))),
            };
        }
        Err(e) => return Err(Failure::input(format!("{option} {shown}: {e}"))),
    };
    let meta = match std::fs::metadata(&resolved) {
        Err(_) => return Ok(Target::File(resolved)),
        Ok(m) if m.is_file() => return Ok(Target::File(resolved)),
        Ok(m) if m.is_dir() => {
            return Err(Failure::input(format!(
                "{option} {shown}: is a directory; give a file name"
            )));
        }
        Ok(m) => m,
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let kind = meta.file_type();
        if kind.is_char_device() || kind.is_fifo() {
            return Ok(Target::Stream(resolved));
        }
        let what = if kind.is_block_device() {
            "a block device"
        } else if kind.is_socket() {
            "a socket"
        } else {
            "not a regular file"
        };
        Err(Failure::input(format!(
            "{option} {shown}: is {what}; give a file, a character device such as /dev/null, \
             a FIFO, or - for standard output"
        )))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        Err(Failure::input(format!(
            "{option} {shown}: is not a regular file"
        )))
    }
}

/// The file a `MODEL` argument names, if it names one (an existing file wins over a shipped
/// name).
pub fn model_file(arg: &str) -> Option<&Path> {
    let path = Path::new(arg);
    path.is_file().then_some(path)
}

/// What identifies an existing regular file after its links: device and inode on Unix, the
/// canonical path elsewhere.
fn identity(path: &Path) -> Option<(u64, u64, PathBuf)> {
    let meta = std::fs::metadata(path)
        .ok()
        .filter(std::fs::Metadata::is_file)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((meta.dev(), meta.ino(), PathBuf::new()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        Some((0, 0, std::fs::canonicalize(path).ok()?))
    }
}

/// Refuses a run whose output is one of its inputs, or two of whose outputs are one file:
/// writing it would destroy the input (or one output the other). Files are the same when they
/// are one file after their symbolic and hard links; an output that does not exist yet is
/// compared by the path it leads to. Each entry is `(option, path)`, e.g. `("-o", ...)` or
/// `("the model", ...)`; `None` entries (options not given) are skipped. Devices, FIFOs and
/// `-` are never the same file as anything.
pub fn distinct(
    outputs: &[(&str, Option<&Path>)],
    inputs: &[(&str, Option<&Path>)],
) -> Result<(), Failure> {
    let given = |list: &[(&str, Option<&Path>)]| -> Vec<(String, PathBuf)> {
        list.iter()
            .filter_map(|(option, path)| Some((option.to_string(), (*path)?.to_path_buf())))
            .collect()
    };
    let (outputs, inputs) = (given(outputs), given(inputs));
    let clash = |what: &str, (o, out): &(String, PathBuf), (i, input): &(String, PathBuf)| {
        Failure::input(format!(
            "{o} {} is the same file as {i} {}: writing it would destroy {what}; give {o} \
             another file",
            out.display(),
            input.display()
        ))
    };
    for output in &outputs {
        let Some(out_id) = identity(&output.1) else {
            continue;
        };
        for input in &inputs {
            if identity(&input.1).as_ref() == Some(&out_id) {
                return Err(clash("the input", output, input));
            }
        }
    }
    for (k, a) in outputs.iter().enumerate() {
        for b in &outputs[k + 1..] {
            let same = match (identity(&a.1), identity(&b.1)) {
                (Some(x), Some(y)) => x == y,
                _ => matches!(
                    (target(&a.0, &a.1), target(&b.0, &b.1)),
                    (Ok(Target::File(x)), Ok(Target::File(y))) if x == y
                ),
            };
            if same {
                return Err(clash("the other output", b, a));
            }
        }
    }
    Ok(())
}

/// Whether `path` is written as a file (renamed into place), so that companion files such as
/// the model sidecar belong beside it; not for `-`, devices and FIFOs.
pub fn is_file(path: &Path) -> bool {
    matches!(target("-o", path), Ok(Target::File(_)))
}

/// Checks an output file before work starts: its extension is one of `extensions` (any, if
/// empty; case-insensitive), and what it leads to ([`target`]) can be written: for a file, its
/// directory exists and a file can be created there (tried with a temporary file, removed at
/// once); a device or FIFO is writable; for `-`, standard output is open.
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
    let file = match target(option, path)? {
        Target::Stdout => return check_stdout(),
        Target::Stream(device) => return check_writable(option, path, &device),
        Target::File(file) => file,
    };
    let dir = parent(&file);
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

/// Checks that this process may write the device or FIFO `device` (without opening it: a
/// FIFO's open waits for a reader).
#[cfg(unix)]
fn check_writable(option: &str, path: &Path, device: &Path) -> Result<(), Failure> {
    use std::os::unix::ffi::OsStrExt;
    let Ok(name) = std::ffi::CString::new(device.as_os_str().as_bytes()) else {
        return Err(Failure::input(format!(
            "{option} {}: the name holds a NUL byte",
            path.display()
        )));
    };
    // SAFETY: `access` reads the NUL-terminated name and touches nothing else.
    if unsafe { libc::access(name.as_ptr(), libc::W_OK) } == 0 {
        Ok(())
    } else {
        Err(Failure::failed(format!(
            "{option} {}: cannot write it: {}",
            path.display(),
            io::Error::last_os_error()
        )))
    }
}

#[cfg(not(unix))]
fn check_writable(_: &str, _: &Path, _: &Path) -> Result<(), Failure> {
    Ok(())
}

/// A temporary file beside `path` (a file [`Target::File`] resolved), with the same extension
/// (some writers choose the format by it), registered for removal on an interrupt.
fn temporary_beside(
    path: &Path,
    shown: &Path,
) -> Result<(tempfile::NamedTempFile, interrupt::Guard), Failure> {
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
            shown.display()
        ))
    };
    let temp = builder.tempfile_in(parent(path)).map_err(failed)?;
    let guard = interrupt::register_file(temp.path(), shown);
    if let Ok(existing) = std::fs::metadata(path) {
        temp.as_file()
            .set_permissions(existing.permissions())
            .map_err(failed)?;
    }
    Ok((temp, guard))
}

/// An output being written: a temporary file to be renamed over a file ([`Target::File`]),
/// or a device, FIFO or standard output written directly.
pub struct Pending {
    /// The output as the user named it, for messages.
    shown: PathBuf,
    kind: PendingKind,
}

enum PendingKind {
    Temporary {
        temp: tempfile::NamedTempFile,
        guard: interrupt::Guard,
        path: PathBuf,
    },
    Direct(File),
}

impl Pending {
    /// Starts writing the output `path` ([`target`]): creates its temporary file, or opens
    /// the device or FIFO (waiting for a FIFO's reader), or takes standard output.
    pub fn create(path: &Path) -> Result<Pending, Failure> {
        let shown = path.to_path_buf();
        let kind = match target("-o", path)? {
            Target::File(file) => {
                let (temp, guard) = temporary_beside(&file, path)?;
                PendingKind::Temporary {
                    temp,
                    guard,
                    path: file,
                }
            }
            Target::Stream(device) => {
                // Appending, so that a descriptor's regular file (`-o /dev/stdout >> log`)
                // keeps what it holds; devices and FIFOs do not care.
                let file = std::fs::OpenOptions::new()
                    .append(true)
                    .open(&device)
                    .map_err(|e| Failure::failed(format!("cannot open {}: {e}", path.display())))?;
                PendingKind::Direct(file)
            }
            Target::Stdout => PendingKind::Direct(stdout_file()?),
        };
        Ok(Pending { shown, kind })
    }

    /// The file to write to.
    pub fn file(&self) -> &File {
        match &self.kind {
            PendingKind::Temporary { temp, .. } => temp.as_file(),
            PendingKind::Direct(file) => file,
        }
    }

    /// Ends the output after everything was written and flushed through [`Pending::file`]: a
    /// temporary file is synced and renamed over its target.
    pub fn commit(self) -> Result<(), Failure> {
        let failed =
            |e: io::Error| Failure::failed(format!("cannot write {}: {e}", self.shown.display()));
        match self.kind {
            PendingKind::Temporary { temp, guard, path } => {
                temp.as_file().sync_all().map_err(failed)?;
                guard
                    .commit(|| temp.persist(&path))
                    .map(drop)
                    .map_err(|e| failed(e.error))
            }
            PendingKind::Direct(_) => Ok(()),
        }
    }
}

/// Standard output as a file of its own (a duplicate of descriptor 1), after flushing what
/// Rust's standard output holds.
#[cfg(unix)]
fn stdout_file() -> Result<File, Failure> {
    use std::os::fd::AsFd;
    check_stdout()?;
    io::stdout().flush().map_err(Failure::output)?;
    io::stdout()
        .as_fd()
        .try_clone_to_owned()
        .map(File::from)
        .map_err(Failure::output)
}

#[cfg(not(unix))]
fn stdout_file() -> Result<File, Failure> {
    Err(Failure::input(
        "-o -: give a file name (or leave -o out for standard output)",
    ))
}

/// Writes `path` ([`target`]) completely or not at all: `write` fills a buffered temporary
/// file beside it, which is flushed, synced and renamed onto `path` when `write` succeeds (on
/// an error the temporary file is removed and `path` is untouched); a device, FIFO or `-` is
/// written directly, and a failed write or flush is an error naming it.
pub fn write_file<T>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&File>) -> Result<T, Failure>,
) -> Result<T, Failure> {
    let pending = Pending::create(path)?;
    let failed = |e: io::Error| Failure::failed(format!("cannot write {}: {e}", path.display()));
    let value = {
        let mut out = BufWriter::new(pending.file());
        let value = write(&mut out)?;
        out.flush().map_err(failed)?;
        value
    };
    pending.commit()?;
    Ok(value)
}

/// Writes `path` ([`target`]) with a writer that takes a path (the plotting and animation
/// library): `write` is given the path of a temporary file with the same extension — beside a
/// file, renamed onto it when `write` succeeds; for a device, FIFO or `-`, in the system's
/// temporary directory, copied there when complete. Its error is reported with `path` in
/// place of the temporary file's.
pub fn write_via_path<T, E: std::fmt::Display>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<T, Failure> {
    let pending = Pending::create(path)?;
    let scratch = match &pending.kind {
        PendingKind::Temporary { .. } => None,
        PendingKind::Direct(_) => {
            let suffix = path
                .extension()
                .map_or_else(String::new, |e| format!(".{}", e.to_string_lossy()));
            let temp = tempfile::Builder::new()
                .prefix(".armdyn-")
                .suffix(&suffix)
                .tempfile()
                .map_err(|e| {
                    Failure::failed(format!(
                        "cannot create a temporary file for {}: {e}",
                        path.display()
                    ))
                })?;
            let guard = interrupt::register_file(temp.path(), path);
            Some((temp, guard))
        }
    };
    let temp_path = match (&pending.kind, &scratch) {
        (_, Some((temp, _))) => temp.path().to_path_buf(),
        (PendingKind::Temporary { temp, .. }, None) => temp.path().to_path_buf(),
        (PendingKind::Direct(_), None) => unreachable!("a direct output has a scratch file"),
    };
    let target = path.display().to_string();
    let value = write(&temp_path).map_err(|e| {
        let text = e
            .to_string()
            .replace(&temp_path.display().to_string(), &target);
        if text.contains(&target) {
            Failure::failed(text)
        } else {
            Failure::failed(format!("{target}: {text}"))
        }
    })?;
    if scratch.is_some() {
        let failed = |e: io::Error| Failure::failed(format!("cannot write {target}: {e}"));
        let mut from = File::open(&temp_path).map_err(failed)?;
        let mut out = BufWriter::new(pending.file());
        io::copy(&mut from, &mut out).map_err(failed)?;
        out.flush().map_err(failed)?;
    }
    drop(scratch);
    pending.commit()?;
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
