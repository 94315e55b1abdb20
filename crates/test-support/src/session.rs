//! One `python3` that runs several programs in turn, each as `__main__` in a fresh namespace
//! with its own `sys.argv`, standard input and captured outputs: a test that checks many cases
//! against SymPy or SciPy pays their import (most of a second for SymPy) once, not per case.

use std::io::{BufRead as _, BufReader, Read as _, Write as _};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::thread::JoinHandle;

/// The interpreter's loop: one JSON request per input line, one JSON reply per output line.
const DRIVER: &str = r#"
import contextlib, io, json, os, runpy, sys, traceback
requests, replies = sys.stdin, sys.stdout
preload_error = None
try:
    exec(compile(sys.argv[1], "<preload>", "exec"), {"__name__": "__preload__"})
except BaseException:
    preload_error = traceback.format_exc()
for line in requests:
    request = json.loads(line)
    out, err = io.StringIO(), io.StringIO()
    error = preload_error
    if error is None:
        saved = (sys.argv, sys.stdin, list(sys.path))
        sys.argv = request["argv"]
        sys.stdin = io.StringIO(request["stdin"])
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                if request["path"] is not None:
                    sys.path.insert(0, os.path.dirname(os.path.abspath(request["path"])))
                    runpy.run_path(request["path"], run_name="__main__")
                else:
                    code = compile(request["source"], request["argv"][0], "exec")
                    exec(code, {"__name__": "__main__", "__builtins__": __builtins__})
        except SystemExit as e:
            if e.code not in (None, 0):
                error = "SystemExit: %r\n" % (e.code,)
        except BaseException:
            error = traceback.format_exc()
        finally:
            sys.argv, sys.stdin, sys.path[:] = saved
    replies.write(json.dumps({"stdout": out.getvalue(), "stderr": err.getvalue(), "error": error}) + "\n")
    replies.flush()
"#;

/// What one program of a [`PythonSession`] printed, and how it failed.
#[derive(Debug, Clone)]
pub struct PythonRun {
    /// Its standard output.
    pub stdout: String,
    /// Its standard error.
    pub stderr: String,
    /// The traceback of the exception that ended it (a `SystemExit` with a non-zero code
    /// included), or of the failed preload; `None` when it ran to its end.
    pub error: Option<String>,
}

impl PythonRun {
    /// Its standard output; panics with its traceback and standard error, naming `what` it
    /// is, when it failed.
    pub fn expect_output(&self, what: &str) -> &str {
        if let Some(error) = &self.error {
            panic!("{what} failed:\n{error}\nstandard error:\n{}", self.stderr);
        }
        &self.stdout
    }
}

/// A `python3` that runs the programs given to it one after the other (in the order given),
/// while the test goes on; [`PythonSession::finish`] collects what they printed.
pub struct PythonSession {
    child: Child,
    stdin: Option<ChildStdin>,
    replies: Option<JoinHandle<Vec<String>>>,
    stderr: Option<JoinHandle<String>>,
    submitted: usize,
}

impl PythonSession {
    /// Starts `python3`, which runs `preload` (e.g. `"import sympy"`) at once, while the
    /// caller prepares the first program.
    pub fn start(preload: &str) -> PythonSession {
        let mut child = Command::new("python3")
            .args(["-c", DRIVER, preload])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot run python3: {e}"));
        let stdout = child.stdout.take().expect("a piped standard output");
        let mut stderr = child.stderr.take().expect("a piped standard error");
        // Both outputs are drained while the programs run, so that neither pipe can fill up
        // and block the interpreter while the test writes the next request.
        let replies = std::thread::spawn(move || {
            BufReader::new(stdout)
                .lines()
                .map_while(Result::ok)
                .collect::<Vec<String>>()
        });
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = stderr.read_to_string(&mut s);
            s
        });
        PythonSession {
            stdin: child.stdin.take(),
            child,
            replies: Some(replies),
            stderr: Some(stderr),
            submitted: 0,
        }
    }

    fn send(&mut self, request: serde_json::Value) -> usize {
        let stdin = self.stdin.as_mut().expect("the session is open");
        writeln!(stdin, "{request}")
            .and_then(|()| stdin.flush())
            .unwrap_or_else(|e| panic!("cannot write to python3: {e}"));
        self.submitted += 1;
        self.submitted - 1
    }

    /// Queues the program `source` (as `python3 -c source args…` would run it, with `stdin`
    /// as its standard input); returns its index among [`PythonSession::finish`]'s runs.
    pub fn run_source(&mut self, source: &str, args: &[&str], stdin: &str) -> usize {
        let mut argv = vec!["-c"];
        argv.extend_from_slice(args);
        self.send(serde_json::json!({"path": null, "source": source, "argv": argv, "stdin": stdin}))
    }

    /// Queues the script `path` (as `python3 path args…` would run it, with `stdin` as its
    /// standard input); returns its index among [`PythonSession::finish`]'s runs.
    pub fn run_script(&mut self, path: &Path, args: &[&str], stdin: &str) -> usize {
        let path = path.to_str().expect("a UTF-8 script path");
        let mut argv = vec![path];
        argv.extend_from_slice(args);
        self.send(serde_json::json!({"path": path, "source": null, "argv": argv, "stdin": stdin}))
    }

    /// Waits for every queued program and returns their runs in the order queued; panics with
    /// the interpreter's standard error when it died before answering them all.
    pub fn finish(mut self) -> Vec<PythonRun> {
        drop(self.stdin.take());
        let lines = self
            .replies
            .take()
            .expect("collected once")
            .join()
            .unwrap_or_default();
        let stderr = self
            .stderr
            .take()
            .expect("collected once")
            .join()
            .unwrap_or_default();
        let status = self.child.wait().expect("python3 finishes");
        assert!(
            status.success() && lines.len() == self.submitted,
            "python3 answered {} of {} programs ({status}):\n{stderr}",
            lines.len(),
            self.submitted
        );
        lines
            .iter()
            .map(|line| {
                let reply: serde_json::Value =
                    serde_json::from_str(line).expect("a JSON reply from the driver");
                let text = |key: &str| reply[key].as_str().unwrap_or("").to_string();
                PythonRun {
                    stdout: text("stdout"),
                    stderr: text("stderr"),
                    error: reply["error"].as_str().map(str::to_string),
                }
            })
            .collect()
    }
}

impl Drop for PythonSession {
    fn drop(&mut self) {
        // A test that panicked before `finish`: end the interpreter rather than leave it.
        if self.replies.is_some() {
            drop(self.stdin.take());
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
