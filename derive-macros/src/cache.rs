//! The derivation cache: generated code by a hash of everything it depends on.
//!
//! Deriving the equations of motion needs Symbolica, and Symbolica allows one process per user
//! at a time: a `rustc` that expands `arm_dynamics!` holds that lock until it exits, and other
//! `rustc` processes that need it wait. So the macro keeps what it generated, keyed by a text
//! that holds everything the output depends on (the validated model as TOML, the code-generation
//! options, the crate version and a fingerprint of the sources behind the macro, see
//! `build.rs`), and re-expanding an unchanged model reads the file instead of starting
//! Symbolica.
//!
//! * Location: `$ARMDYN_CACHE_DIR` if set, else `$XDG_CACHE_HOME/armdyn`, else
//!   `$HOME/.cache/armdyn`, else `armdyn` in the temporary directory.
//! * One file per key, named by the key's FNV-1a 64-bit hash (stable across builds and
//!   platforms, unlike `std`'s `DefaultHasher`). The entry stores the full key verbatim, then
//!   the payload's hash and length, then the payload. A read compares the stored key with the
//!   requested one byte for byte and checks the payload's hash and length, so an entry of
//!   another key whose hash collides with this one's, and a truncated or corrupt entry, are
//!   detected and ignored (the caller then regenerates and overwrites it).
//! * Writes go to a temporary file in the same directory that is then renamed over the entry, so
//!   a reader never sees half an entry, even with several `rustc` processes at once.
//! * The cache is an optimisation only: every failure to read or write it is ignored.
//!
//! Deleting the directory is always safe.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// First line of every entry; bump the number when the format changes.
const MAGIC: &str = "armdyn-macros derivation cache v2";

/// A directory of cached expansions.
#[derive(Debug, Clone)]
pub(crate) struct Cache {
    dir: PathBuf,
    /// The hash that names a key's file: [`fnv1a64`]; tests replace it to force collisions.
    file_hash: fn(&[u8]) -> u64,
}

impl Cache {
    /// A cache in `dir` (created on the first write).
    pub(crate) fn new(dir: impl Into<PathBuf>) -> Cache {
        Cache {
            dir: dir.into(),
            file_hash: fnv1a64,
        }
    }

    /// A cache whose file names come from `file_hash` instead of [`fnv1a64`], so that tests
    /// can give different keys the same file.
    #[cfg(test)]
    fn with_file_hash(dir: impl Into<PathBuf>, file_hash: fn(&[u8]) -> u64) -> Cache {
        Cache {
            dir: dir.into(),
            file_hash,
        }
    }

    /// The cache at its default location (see the module documentation).
    pub(crate) fn from_env() -> Cache {
        let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
        let dir = if let Some(dir) = var("ARMDYN_CACHE_DIR") {
            PathBuf::from(dir)
        } else if let Some(xdg) = var("XDG_CACHE_HOME") {
            PathBuf::from(xdg).join("armdyn")
        } else if let Some(home) = var("HOME") {
            PathBuf::from(home).join(".cache").join("armdyn")
        } else {
            std::env::temp_dir().join("armdyn")
        };
        Cache::new(dir)
    }

    /// The file that holds the entry for `key`.
    pub(crate) fn entry_path(&self, key: &str) -> PathBuf {
        self.dir
            .join(format!("{:016x}.tokens", (self.file_hash)(key.as_bytes())))
    }

    /// The value stored for `key`, or `None` when there is none or it is unreadable, truncated
    /// or corrupt.
    pub(crate) fn get(&self, key: &str) -> Option<String> {
        let text = fs::read_to_string(self.entry_path(key)).ok()?;
        decode(&text, key).map(str::to_owned)
    }

    /// Stores `value` for `key`, replacing any previous entry atomically. Returns whether the
    /// entry was written; a failure leaves no partial file behind and is otherwise ignored.
    pub(crate) fn put(&self, key: &str, value: &str) -> bool {
        let target = self.entry_path(key);
        if fs::create_dir_all(&self.dir).is_err() {
            return false;
        }
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let temp = self.dir.join(format!(
            ".{:016x}.{}.{}.tmp",
            (self.file_hash)(key.as_bytes()),
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let written = write_new(&temp, encode(key, value).as_bytes()).is_ok()
            && fs::rename(&temp, &target).is_ok();
        if !written {
            let _ = fs::remove_file(&temp);
        }
        written
    }
}

/// Writes `bytes` to a new file at `path` and flushes it to disk.
fn write_new(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

/// An entry: the magic line, `key <length in bytes>`, the key verbatim and a newline,
/// `payload <FNV-1a hash> <length in bytes>`, then the payload verbatim.
fn encode(key: &str, value: &str) -> String {
    format!(
        "{MAGIC}\nkey {}\n{key}\npayload {:016x} {}\n{value}",
        key.len(),
        fnv1a64(value.as_bytes()),
        value.len()
    )
}

/// The payload of an entry, if the stored key equals `key` and the payload matches its hash
/// and length.
fn decode<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    let rest = text.strip_prefix(MAGIC)?.strip_prefix('\n')?;
    let (key_line, rest) = rest.split_once('\n')?;
    let key_len: usize = key_line.strip_prefix("key ")?.parse().ok()?;
    let stored_key = rest.get(..key_len)?;
    if stored_key != key {
        return None;
    }
    let rest = rest[key_len..].strip_prefix('\n')?;
    let (payload_line, payload) = rest.split_once('\n')?;
    let expected = format!(
        "payload {:016x} {}",
        fnv1a64(payload.as_bytes()),
        payload.len()
    );
    (payload_line == expected).then_some(payload)
}

/// The 64-bit FNV-1a hash of `bytes`.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_reference_values() {
        // From the FNV reference test suite.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_stored_value_is_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path().join("nested").join("cache"));
        assert_eq!(cache.get("model A"), None);
        assert!(cache.put("model A", "pub struct A;\n\u{3b8} line two"));
        assert!(cache.put("model B", ""));
        assert_eq!(
            cache.get("model A").as_deref(),
            Some("pub struct A;\n\u{3b8} line two")
        );
        assert_eq!(cache.get("model B").as_deref(), Some(""));
        assert_eq!(cache.get("model C"), None);
        // Overwriting replaces the entry.
        assert!(cache.put("model A", "pub struct A2;"));
        assert_eq!(cache.get("model A").as_deref(), Some("pub struct A2;"));
        // No temporary files are left behind.
        let names: Vec<_> = fs::read_dir(dir.path().join("nested").join("cache"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
        assert!(names.iter().all(|n| n.ends_with(".tokens")), "{names:?}");
    }

    #[test]
    fn corrupt_or_truncated_entries_are_ignored() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::new(dir.path());
        let key = "the key";
        assert!(cache.put(key, "fn generated() {}"));
        let path = cache.entry_path(key);
        let good = fs::read_to_string(&path).unwrap();

        // Truncated payload.
        fs::write(&path, &good[..good.len() - 3]).unwrap();
        assert_eq!(cache.get(key), None);
        // Same length, one byte changed.
        fs::write(&path, good.replace("generated", "generatex")).unwrap();
        assert_eq!(cache.get(key), None);
        // Garbage, empty, and not UTF-8.
        fs::write(&path, "garbage").unwrap();
        assert_eq!(cache.get(key), None);
        fs::write(&path, "").unwrap();
        assert_eq!(cache.get(key), None);
        fs::write(&path, [0xff, 0xfe, 0x00]).unwrap();
        assert_eq!(cache.get(key), None);
        // The key's length right but its text changed.
        fs::write(&path, good.replace("the key", "the kez")).unwrap();
        assert_eq!(cache.get(key), None);

        // Regenerating overwrites the bad entry.
        assert!(cache.put(key, "fn generated() {}"));
        assert_eq!(cache.get(key).as_deref(), Some("fn generated() {}"));
    }

    #[test]
    fn keys_whose_file_names_collide_never_read_each_other() {
        let dir = tempfile::tempdir().unwrap();
        // Every key hashes to the same file name.
        let cache = Cache::with_file_hash(dir.path(), |_| 0x0123_4567_89ab_cdef);
        // Keys that differ only after a shared prefix, and in length.
        let (a, b) = ("model = \"a\"\nlinks = 2", "model = \"a\"\nlinks = 3\n");
        assert_eq!(cache.entry_path(a), cache.entry_path(b));
        assert!(cache.put(a, "pub struct A;"));
        assert_eq!(cache.get(a).as_deref(), Some("pub struct A;"));
        assert_eq!(cache.get(b), None, "key b read key a's entry");
        // b overwrites the shared file: now a misses and b hits.
        assert!(cache.put(b, "pub struct B;"));
        assert_eq!(cache.get(a), None, "key a read key b's entry");
        assert_eq!(cache.get(b).as_deref(), Some("pub struct B;"));
        // A prefix of the stored key is not a match either.
        assert_eq!(cache.get("model = \"a\"\nlinks = 3"), None);
        let names = fs::read_dir(dir.path()).unwrap().count();
        assert_eq!(names, 1, "both keys share one file");
    }

    #[test]
    fn an_unwritable_cache_is_not_an_error() {
        let dir = tempfile::tempdir().unwrap();
        // The cache directory's place is taken by a file.
        let blocked = dir.path().join("cache");
        fs::write(&blocked, "not a directory").unwrap();
        let cache = Cache::new(&blocked);
        assert!(!cache.put("key", "value"));
        assert_eq!(cache.get("key"), None);
    }
}
