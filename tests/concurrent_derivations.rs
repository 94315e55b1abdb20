//! Symbolica allows one thread per user without a licence. armdyn serializes all use: these
//! tests derive from many threads of one process and from several processes at once, and
//! check that every derivation succeeds with the same result, and that a process that cannot
//! get the lock in time fails with an error naming the holder instead of aborting.
//!
//! The parent test never touches Symbolica itself (it would hold the lock until it exits);
//! it re-runs this test binary as child processes.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use armdyn_symbolic::equations::{Format, render};
use armdyn_symbolic::{DeriveError, derive};

const CHILD: &str = "ARMDYN_TEST_CHILD";

/// The child's work: derive the 2- and 3-link arms from 8 threads and print a digest.
#[test]
fn child_derivation() {
    let Ok(mode) = std::env::var(CHILD) else {
        return; // only meaningful as a child process
    };
    if mode == "hold" {
        let d = derive(&common::shipped("one_link")).unwrap();
        assert_eq!(d.dof(), 1);
        println!("holding");
        std::thread::sleep(Duration::from_secs(4));
        return;
    }
    if mode == "impatient" {
        match derive(&common::shipped("one_link")) {
            Err(DeriveError::Engine(e)) => println!("ENGINE-ERROR: {e}"),
            Ok(_) => println!("DERIVED"),
            Err(e) => println!("OTHER-ERROR: {e}"),
        }
        return;
    }
    let handles: Vec<_> = (0..8)
        .map(|i| {
            std::thread::spawn(move || {
                let name = if i % 2 == 0 { "two_link" } else { "three_link" };
                let d = derive(&common::shipped(name)).unwrap();
                (name, render(&d, Format::Json, false))
            })
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for (name, json) in &results {
        let first = results.iter().find(|(n, _)| n == name).unwrap();
        assert_eq!(json, &first.1, "threads disagree on {name}");
    }
    let digest: u64 = results
        .iter()
        .flat_map(|(_, j)| j.bytes())
        .fold(1469598103934665603, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(1099511628211)
        });
    println!("DIGEST {digest:x}");
}

fn child(mode: &str) -> Command {
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.args([
        "child_derivation",
        "--exact",
        "--nocapture",
        "--test-threads=1",
    ])
    .env(CHILD, mode)
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    c
}

#[test]
fn many_threads_in_several_processes_all_succeed() {
    let children: Vec<_> = (0..3).map(|_| child("threads").spawn().unwrap()).collect();
    let mut digests = Vec::new();
    for c in children {
        let out = c.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "child failed: {stdout}\n{stderr}");
        let digest = stdout
            .lines()
            .find_map(|l| l.strip_prefix("DIGEST "))
            .unwrap_or_else(|| panic!("no digest in {stdout}"))
            .to_string();
        digests.push(digest);
    }
    assert!(digests.windows(2).all(|w| w[0] == w[1]), "{digests:?}");
}

#[test]
fn a_process_that_cannot_get_the_lock_in_time_names_the_holder() {
    let mut holder = child("hold").spawn().unwrap();
    // Wait until the holder has derived (it then holds the lock for 4 s).
    let start = Instant::now();
    let lock = armdyn_symbolic::engine::lock_path();
    while std::fs::read_to_string(&lock).map_or(true, |s| !s.contains(&holder.id().to_string())) {
        assert!(
            start.elapsed() < Duration::from_secs(600),
            "holder never took the lock"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child("impatient")
        .env("ARMDYN_LOCK_TIMEOUT", "0.5")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "impatient child crashed: {stdout}\n{stderr}"
    );
    let line = stdout
        .lines()
        .find_map(|l| l.find("ENGINE-ERROR").map(|i| &l[i..]))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        line.contains(&format!("process {}", holder.id())),
        "holder not named: {line}"
    );
    assert!(
        stderr.contains("waiting for Symbolica"),
        "no waiting message: {stderr}"
    );
    assert!(holder.wait().unwrap().success());
}
