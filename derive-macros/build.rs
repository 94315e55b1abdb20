//! Computes `ARMDYN_MACROS_BUILD_ID`, a fingerprint of the sources that decide what the macro
//! generates, so that the derivation cache (`src/cache.rs`) is not reused across changes of the
//! macro, the model layer, the derivation or the code generator that keep the version number.
//!
//! In a workspace checkout the sibling crates' sources are hashed (and watched); where they are
//! not there (a published package), the fingerprint covers this crate's own sources only and
//! the crate versions in the cache key do the rest.

use std::fs;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let inputs = [
        manifest.join("src"),
        manifest.join("Cargo.toml"),
        manifest.join("../crates/model/src"),
        manifest.join("../crates/symbolic/src"),
        manifest.join("../crates/codegen/src"),
        manifest.join("../crates/spatial/src"),
        manifest.join("../crates/expr/src"),
        manifest.join("../crates/model/Cargo.toml"),
        manifest.join("../crates/symbolic/Cargo.toml"),
        manifest.join("../crates/codegen/Cargo.toml"),
        manifest.join("../crates/spatial/Cargo.toml"),
        // Pins the Symbolica version.
        manifest.join("../Cargo.toml"),
    ];
    let mut files = Vec::new();
    for input in &inputs {
        if input.exists() {
            println!("cargo:rerun-if-changed={}", input.display());
            collect(input, &mut files);
        }
    }
    files.sort();
    let mut hash = Fnv::new();
    for file in &files {
        if let Ok(bytes) = fs::read(file) {
            let relative = file.strip_prefix(&manifest).unwrap_or(file);
            hash.write(relative.to_string_lossy().as_bytes());
            hash.write(&[0]);
            hash.write(&(bytes.len() as u64).to_le_bytes());
            hash.write(&bytes);
        }
    }
    println!("cargo:rustc-env=ARMDYN_MACROS_BUILD_ID={:016x}", hash.0);
}

/// Every file under `path` (or `path` itself when it is a file).
fn collect(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_file() {
        out.push(path.to_path_buf());
    } else if let Ok(entries) = fs::read_dir(path) {
        for entry in entries.flatten() {
            collect(&entry.path(), out);
        }
    }
}

/// FNV-1a, 64 bit (the same function as the cache's).
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}
