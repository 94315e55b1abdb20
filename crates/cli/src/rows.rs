//! Trajectory rows (the CSV every motion command writes) and where they go.

use std::io::{self, Write};
use std::path::Path;

use armdyn_sim::{CsvRows, EnergyBalance, Sample, SampleSink, WriteError, header_in};
use clap::Args;

use crate::failure::Failure;
use crate::output;
use crate::units;

/// The default of `--max-rows`: 10⁷ rows, about 2.5 GB of CSV for a two-link arm.
pub const DEFAULT_MAX_ROWS: u64 = 10_000_000;

/// `--max-rows`: the bound on a motion's rows, checked before any work.
#[derive(Args, Debug, Clone)]
pub struct RowLimit {
    /// The most CSV rows the command may write (the default, 10⁷ rows, is about 2.5 GB of CSV
    /// for a two-link arm). Rows are written as they are computed, so memory does not grow
    /// with the length of the run; this bounds the output's size.
    #[arg(long, value_name = "ROWS", default_value_t = DEFAULT_MAX_ROWS)]
    pub max_rows: u64,
}

impl RowLimit {
    /// An error naming `--max-rows` when the `rows` of a run over `[0, t_end]` every `dt`
    /// exceed the limit.
    pub fn check(&self, rows: u64, t_end: f64, dt: f64) -> Result<(), Failure> {
        if rows <= self.max_rows {
            return Ok(());
        }
        Err(Failure::input(format!(
            "{rows} rows (over {} s every {} s) are more than --max-rows {}; raise --max-rows \
             or --dt",
            units::time(t_end),
            units::time(dt),
            self.max_rows
        )))
    }
}

/// Why a row was not written.
#[derive(Debug)]
pub enum RowError {
    /// A value is NaN or infinite: the row and everything after it are left out.
    NonFinite {
        /// The row's 1-based number (the CSV line is one more, after the header).
        row: u64,
        /// The row's time.
        t: f64,
        /// The column's name.
        column: String,
        /// The value.
        value: f64,
    },
    /// Writing failed.
    Write(Failure),
}

impl RowError {
    /// The failure for a run `what` whose rows went to `destination`: a non-finite value says
    /// where it first appeared and how many rows before it were kept.
    pub fn failure(self, what: &str, destination: &str) -> Failure {
        match self {
            RowError::Write(f) => f,
            RowError::NonFinite {
                row,
                t,
                column,
                value,
            } => Failure::failed(format!(
                "{what}: {column} = {value} is not finite at t = {} s (row {row}, line {} of the \
                 CSV); the {} rows before it were written to {destination}",
                units::time(t),
                row + 1,
                row - 1
            )),
        }
    }
}

/// What a motion's rows come to, kept while they are written: first and last rows, the
/// energy balance (drift and the energy that moves) and the largest torque.
#[derive(Debug, Clone, Copy, Default)]
pub struct RowStats<const N: usize, const D: usize = 2> {
    /// Rows written.
    pub rows: u64,
    /// The first row.
    pub first: Option<Sample<N, D>>,
    /// The last row.
    pub last: Option<Sample<N, D>>,
    /// The rows' energies: `max |E(t) − E(0)|` and the energy that moves.
    pub energy: EnergyBalance,
    /// The largest `|τᵢ|`.
    pub peak_torque: f64,
}

impl<const N: usize, const D: usize> RowStats<N, D> {
    fn add(&mut self, s: &Sample<N, D>) {
        self.rows += 1;
        self.first.get_or_insert(*s);
        self.energy.add(s);
        self.peak_torque = s.tau.iter().fold(self.peak_torque, |m, v| m.max(v.abs()));
        self.last = Some(*s);
    }
}

/// Writes a motion's rows as CSV to a file or standard output as they come (buffered), after
/// checking that every value is finite; keeps [`RowStats`]. A file's rows go to a temporary
/// file beside it, renamed onto it by [`RowWriter::finish`], so a failed or interrupted run
/// leaves the file as it was.
pub struct RowWriter<const N: usize, const D: usize = 2> {
    csv: CsvRows<Box<dyn Write>, N, D>,
    names: Vec<String>,
    destination: String,
    /// For `-o`: the output being written (for a file, the temporary file beside it that is
    /// renamed onto it by [`RowWriter::finish`]).
    file: Option<output::Pending>,
    stats: RowStats<N, D>,
}

impl<const N: usize, const D: usize> RowWriter<N, D> {
    /// Starts the CSV (header line) in `output`, or on standard output when it is `None`.
    pub fn create(output: Option<&Path>) -> Result<Self, Failure> {
        Self::with_columns(output, Vec::new())
    }

    /// [`RowWriter::create`] with the columns `extra` after the trajectory's; their values
    /// come with each row through [`RowWriter::push_with`].
    pub fn with_columns(output: Option<&Path>, extra: Vec<String>) -> Result<Self, Failure> {
        let destination = destination(output);
        let mut file = None;
        let writer: Box<dyn Write> = match output {
            Some(path) => {
                let pending = output::Pending::create(path)?;
                let handle = pending
                    .file()
                    .try_clone()
                    .map_err(|e| Failure::failed(format!("cannot create {destination}: {e}")))?;
                file = Some(pending);
                Box::new(io::BufWriter::new(handle))
            }
            None => {
                output::check_stdout()?;
                Box::new(io::BufWriter::new(io::stdout().lock()))
            }
        };
        let csv = CsvRows::with_columns(writer, &destination, &extra).map_err(write_failure)?;
        let mut names = header_in(N, D);
        names.extend(extra);
        Ok(RowWriter {
            csv,
            names,
            destination,
            file,
            stats: RowStats::default(),
        })
    }

    /// Where the rows go, for messages.
    pub fn destination(&self) -> &str {
        &self.destination
    }

    /// Flushes the rows (for a file: syncs the temporary file and renames it onto the file);
    /// returns their statistics.
    pub fn finish(self) -> Result<RowStats<N, D>, Failure> {
        let mut writer = self.csv.finish().map_err(write_failure)?;
        writer.flush().map_err(|e| {
            if e.kind() == io::ErrorKind::BrokenPipe {
                Failure::BrokenPipe
            } else {
                Failure::failed(format!("cannot write {}: {e}", self.destination))
            }
        })?;
        drop(writer);
        if let Some(pending) = self.file {
            pending.commit()?;
        }
        Ok(self.stats)
    }
}

impl<const N: usize, const D: usize> SampleSink<N, D> for RowWriter<N, D> {
    type Error = RowError;
    fn push(&mut self, sample: &Sample<N, D>) -> Result<(), RowError> {
        self.push_with(sample, &[])
    }
}

impl<const N: usize, const D: usize> RowWriter<N, D> {
    /// Writes one row: `sample`, then `extra` for the extra columns of
    /// [`RowWriter::with_columns`]. Every value must be finite.
    pub fn push_with(&mut self, sample: &Sample<N, D>, extra: &[f64]) -> Result<(), RowError> {
        let values = sample.values().chain(extra.iter().copied());
        if let Some((i, value)) = values.enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(RowError::NonFinite {
                row: self.stats.rows + 1,
                t: sample.t,
                column: self.names[i].clone(),
                value,
            });
        }
        self.csv
            .push_with(sample, extra)
            .map_err(|e| RowError::Write(write_failure(e)))?;
        self.stats.add(sample);
        Ok(())
    }
}

impl<const N: usize, const D: usize> RowWriter<N, D> {
    /// Ends the rows after `error` in a run `what`: a write error as it is; otherwise the rows
    /// so far are flushed and the error says where it happened.
    pub fn stop(self, error: RowError, what: &str) -> Failure {
        if let RowError::Write(f) = error {
            return f;
        }
        let destination = self.destination.clone();
        match self.finish() {
            Ok(_) => error.failure(what, &destination),
            Err(f) => f,
        }
    }
}

/// Writes `samples` as CSV to `output`, or to standard output when it is `None`; a value that
/// is not finite ends the rows there with an error naming `what`, the row and the column.
pub fn write<const N: usize, const D: usize>(
    samples: &[Sample<N, D>],
    output: Option<&Path>,
    what: &str,
) -> Result<RowStats<N, D>, Failure> {
    let mut writer = RowWriter::create(output)?;
    for s in samples {
        if let Err(e) = writer.push(s) {
            return Err(writer.stop(e, what));
        }
    }
    writer.finish()
}

/// Writes the rows `row(t)` for each of `times` as they are computed (see [`write`](fn@write)). When
/// `row` fails, the rows before are kept and its failure is returned.
pub fn write_each<const N: usize, const D: usize>(
    times: impl Iterator<Item = f64>,
    mut row: impl FnMut(f64) -> Result<Sample<N, D>, Failure>,
    output: Option<&Path>,
    what: &str,
) -> Result<RowStats<N, D>, Failure> {
    let mut writer = RowWriter::create(output)?;
    for t in times {
        let sample = match row(t) {
            Ok(s) => s,
            Err(failure) => {
                writer.finish()?;
                return Err(failure);
            }
        };
        if let Err(e) = writer.push(&sample) {
            return Err(writer.stop(e, what));
        }
    }
    writer.finish()
}

fn write_failure(e: WriteError) -> Failure {
    // A reader that closed the pipe (`armdyn simulate ... | head`) ends the run quietly; the
    // CSV writer wraps the I/O error, so look for its kind in the whole chain.
    if format!("{e:?}").contains("BrokenPipe") {
        Failure::BrokenPipe
    } else {
        Failure::failed(e.to_string())
    }
}

/// Where the rows went, for messages.
pub fn destination(output: Option<&Path>) -> String {
    output.map_or_else(
        || "standard output".to_string(),
        |p| p.display().to_string(),
    )
}

/// Writes one line to standard error, prefixed with `armdyn: ` (ignoring a closed stderr).
pub fn note(message: &str) {
    let _ = writeln!(io::stderr().lock(), "armdyn: {message}");
}

/// Writes a warning to standard error, `armdyn: warning: MESSAGE`.
pub fn warning(message: &str) {
    let _ = writeln!(io::stderr().lock(), "armdyn: warning: {message}");
}
