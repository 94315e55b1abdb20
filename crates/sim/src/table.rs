//! Trajectories as CSV, and CSV files as tables of named `f64` columns.
//!
//! A trajectory of an `N`-link arm is written with the header
//! `t,q1,…,qN,qd1,…,qdN,qdd1,…,qddN,tau1,…,tauN,kinetic,potential,total,hand_x,hand_y`
//! (SI units, radians), one row per sample, every number in its shortest form that reads back
//! to the same `f64`.
//!
//! [`Table`] reads any such file without knowing `N`: a full trajectory, recorded angles
//! (`t,q1,…,qN`) or recorded torques (`t,tau1,…,tauN`).

use std::fs::File;
use std::io::{self, Read, Write};
use std::path::Path;

use thiserror::Error;

use crate::simulate::{Sample, SampleSink, Trajectory};

/// Why writing a CSV failed.
#[derive(Debug, Error)]
pub enum WriteError {
    /// The file could not be created or written.
    #[error("cannot write {file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: io::Error,
    },
    /// The CSV writer failed.
    #[error("cannot write {file}: {source}")]
    Csv {
        /// The file.
        file: String,
        /// The CSV error.
        source: csv::Error,
    },
    /// A row's extra values do not match the extra columns of the header.
    #[error("cannot write {file}: a row has {found} extra values for {expected} extra columns")]
    Columns {
        /// The file.
        file: String,
        /// The extra columns of the header.
        expected: usize,
        /// The extra values given.
        found: usize,
    },
}

/// Why reading a CSV into a [`Table`] (or a table into a trajectory or torque table) failed.
/// Lines and columns are 1-based; `file` is the path or the name given to the reader.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: io::Error,
    },
    /// The CSV syntax is broken (e.g. an unterminated quote, invalid UTF-8).
    #[error("{file}:{line}: malformed CSV: {message}")]
    Malformed {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// The parser's message.
        message: String,
    },
    /// A line is longer than [`MAX_LINE`](crate::lines::MAX_LINE) bytes.
    #[error("{file}:{line}: longer than {limit} bytes without a newline (1 MiB); not read further")]
    LineTooLong {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// The limit, bytes.
        limit: usize,
    },
    /// The file has no header line.
    #[error("{file}: empty file (no header line)")]
    Empty {
        /// The file.
        file: String,
    },
    /// The file has a header but no data rows.
    #[error("{file}: no data rows after the header")]
    NoRows {
        /// The file.
        file: String,
    },
    /// A header cell is empty or repeats an earlier one.
    #[error("{file}:1:{column}: bad column name {name:?} (empty or repeated)")]
    BadColumnName {
        /// The file.
        file: String,
        /// The column.
        column: usize,
        /// The name.
        name: String,
    },
    /// A row has a different number of cells than the header.
    #[error("{file}:{line}: {found} cells, but the header has {expected} columns")]
    Ragged {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// Columns in the header.
        expected: usize,
        /// Cells in this row.
        found: usize,
    },
    /// A cell is not a number.
    #[error("{file}:{line}:{column}: {cell:?} in column `{name}` is not a number")]
    NotNumeric {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// The column.
        column: usize,
        /// The column's name.
        name: String,
        /// The cell's text.
        cell: String,
    },
    /// A required column is missing.
    #[error("{file}: missing column `{name}`")]
    MissingColumn {
        /// The file.
        file: String,
        /// The column's name.
        name: String,
    },
    /// The file has neither `q1…` nor `tau1…` columns, so the number of joints is unknown.
    #[error("{file}: no joint columns (neither q1 nor tau1)")]
    NoJoints {
        /// The file.
        file: String,
    },
    /// The file's number of joints differs from the one asked for.
    #[error("{file}: {found} joints, expected {expected}")]
    WrongJointCount {
        /// The file.
        file: String,
        /// The number asked for.
        expected: usize,
        /// The number in the file.
        found: usize,
    },
    /// The `t` column is not finite and strictly increasing.
    #[error(
        "{file}:{line}: t = {} does not increase past the previous t = {}",
        ::armdyn_model::seconds_apart(*t, *previous)[0],
        ::armdyn_model::seconds_apart(*t, *previous)[1]
    )]
    NonIncreasingTime {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// This row's time.
        t: f64,
        /// The previous row's time.
        previous: f64,
    },
    /// The `t` column has a NaN or infinite value.
    #[error("{file}:{line}: t = {t} is not finite")]
    NonFiniteTime {
        /// The file.
        file: String,
        /// The line.
        line: u64,
        /// The value.
        t: f64,
    },
}

/// The trajectory header for a planar arm of `n` joints (`header_in(n, 2)`).
pub fn header(n: usize) -> Vec<String> {
    header_in(n, 2)
}

/// The trajectory header for `n` joints and a hand in `d` dimensions: `t`, `q1…`, `qd1…`,
/// `qdd1…`, `tau1…`, `kinetic`, `potential`, `total`, then `hand_x`, `hand_y` (and `hand_z`
/// when `d = 3`).
pub fn header_in(n: usize, d: usize) -> Vec<String> {
    let mut names = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd", "tau"] {
        names.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    names.extend(
        ["kinetic", "potential", "total"]
            .iter()
            .map(|s| s.to_string()),
    );
    names.extend(["x", "y", "z"].iter().take(d).map(|a| format!("hand_{a}")));
    names
}

impl<const N: usize, const D: usize> Sample<N, D> {
    /// The row's values in [`header`] (or [`header_in`]) order: `t, q, q̇, q̈, τ, kinetic,
    /// potential, total, hand_x, hand_y` (and `hand_z` for a spatial arm).
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        core::iter::once(self.t)
            .chain(self.q.iter().copied())
            .chain(self.qd.iter().copied())
            .chain(self.qdd.iter().copied())
            .chain(self.tau.iter().copied())
            .chain([self.kinetic, self.potential, self.total])
            .chain(self.hand.iter().copied())
    }
}

/// Writes trajectory rows as CSV one at a time, as a [`SampleSink`]: the [`header`] when
/// created, then one line per pushed sample. Allocates nothing per row.
pub struct CsvRows<W: Write, const N: usize, const D: usize = 2> {
    writer: csv::Writer<W>,
    buffer: ryu::Buffer,
    file: String,
    rows: u64,
    /// The number of columns after the trajectory's ([`CsvRows::with_columns`]).
    extra: usize,
}

impl<W: Write, const N: usize, const D: usize> CsvRows<W, N, D> {
    /// Starts the CSV on `writer` (the header line); `file` names the destination in errors.
    ///
    /// # Errors
    ///
    /// [`WriteError`] if writing the header fails.
    pub fn new(writer: W, file: &str) -> Result<Self, WriteError> {
        Self::with_columns(writer, file, &[])
    }

    /// Starts the CSV on `writer` with the [`header_in`] columns followed by `extra` (such as
    /// a tracking run's desired coordinates); each row's values for them are given to
    /// [`CsvRows::push_with`].
    ///
    /// # Errors
    ///
    /// [`WriteError`] if writing the header fails.
    pub fn with_columns(writer: W, file: &str, extra: &[String]) -> Result<Self, WriteError> {
        let mut writer = csv::Writer::from_writer(writer);
        let mut names = header_in(N, D);
        names.extend(extra.iter().cloned());
        writer
            .write_record(names)
            .map_err(|source| WriteError::Csv {
                file: file.to_string(),
                source,
            })?;
        Ok(CsvRows {
            writer,
            buffer: ryu::Buffer::new(),
            file: file.to_string(),
            rows: 0,
            extra: extra.len(),
        })
    }

    /// Writes one row: the sample's values, then `extra`, one value per extra column.
    ///
    /// # Errors
    ///
    /// [`WriteError::Columns`] if `extra` does not have one value per extra column, else
    /// [`WriteError`] if writing fails.
    pub fn push_with(&mut self, sample: &Sample<N, D>, extra: &[f64]) -> Result<(), WriteError> {
        if extra.len() != self.extra {
            return Err(WriteError::Columns {
                file: self.file.clone(),
                expected: self.extra,
                found: extra.len(),
            });
        }
        let csv_err = |source| WriteError::Csv {
            file: self.file.clone(),
            source,
        };
        for v in sample.values().chain(extra.iter().copied()) {
            self.writer
                .write_field(format_f64(&mut self.buffer, v))
                .map_err(csv_err)?;
        }
        self.writer.write_record(None::<&[u8]>).map_err(csv_err)?;
        self.rows += 1;
        Ok(())
    }

    /// The rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes the rows and returns the writer.
    ///
    /// # Errors
    ///
    /// [`WriteError`] if flushing fails.
    pub fn finish(self) -> Result<W, WriteError> {
        let file = self.file;
        self.writer.into_inner().map_err(|e| WriteError::Io {
            file,
            source: e.into_error(),
        })
    }
}

impl<W: Write, const N: usize, const D: usize> SampleSink<N, D> for CsvRows<W, N, D> {
    type Error = WriteError;
    fn push(&mut self, sample: &Sample<N, D>) -> Result<(), WriteError> {
        self.push_with(sample, &[])
    }
}

/// Writes the samples as CSV with the trajectory [`header`]; `file` names the destination in
/// errors.
///
/// # Errors
///
/// [`WriteError`] if writing fails.
pub fn write_samples<W: Write, const N: usize, const D: usize>(
    samples: &[Sample<N, D>],
    writer: W,
    file: &str,
) -> Result<(), WriteError> {
    let mut rows = CsvRows::<W, N, D>::new(writer, file)?;
    for s in samples {
        rows.push(s)?;
    }
    rows.finish().map(|_| ())
}

/// The shortest decimal that reads back to `v` (`NaN`, `inf`, `-inf` for non-finite values;
/// `0.0` for either zero).
fn format_f64(buffer: &mut ryu::Buffer, v: f64) -> &str {
    if v == 0.0 {
        "0.0"
    } else if v.is_nan() {
        "NaN"
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }
    } else {
        buffer.format_finite(v)
    }
}

impl<const N: usize, const D: usize> Trajectory<N, D> {
    /// Writes the rows as CSV (see [`write_samples`]).
    ///
    /// # Errors
    ///
    /// [`WriteError`] if writing fails.
    pub fn write_csv<W: Write>(&self, writer: W) -> Result<(), WriteError> {
        write_samples(&self.samples, writer, "<writer>")
    }

    /// Writes the rows as CSV to the file at `path`.
    ///
    /// # Errors
    ///
    /// [`WriteError`] naming the file if it cannot be created or written.
    pub fn write_csv_file(&self, path: impl AsRef<Path>) -> Result<(), WriteError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = File::create(path).map_err(|source| WriteError::Io {
            file: name.clone(),
            source,
        })?;
        write_samples(&self.samples, io::BufWriter::new(file), &name)
    }

    /// The samples of a full trajectory table (every column of [`header_in`]`(N, D)`), without
    /// integrator statistics.
    ///
    /// # Errors
    ///
    /// [`ReadError::WrongJointCount`] or [`ReadError::MissingColumn`].
    pub fn from_table(table: &Table) -> Result<Self, ReadError> {
        table.expect_joints(N)?;
        let names = header_in(N, D);
        let columns: Vec<&[f64]> = names
            .iter()
            .map(|name| table.require(name))
            .collect::<Result<_, _>>()?;
        let samples = (0..table.len())
            .map(|r| {
                let c = |i: usize| columns[i][r];
                let v = |base: usize| {
                    armdyn_runtime::nalgebra::SVector::<f64, N>::from_fn(|i, _| c(base + i))
                };
                let e = 1 + 4 * N;
                Sample {
                    t: c(0),
                    q: v(1),
                    qd: v(1 + N),
                    qdd: v(1 + 2 * N),
                    tau: v(1 + 3 * N),
                    kinetic: c(e),
                    potential: c(e + 1),
                    total: c(e + 2),
                    hand: armdyn_runtime::nalgebra::SVector::<f64, D>::from_fn(|i, _| c(e + 3 + i)),
                }
            })
            .collect();
        Ok(Trajectory {
            samples,
            stats: Default::default(),
            output_evaluations: 0,
            implicit: None,
        })
    }
}

impl ReadError {
    /// The error of reading `file` that failed with `source`: [`ReadError::LineTooLong`] for
    /// the error of a [`LineLimited`](crate::lines::LineLimited) reader, else
    /// [`ReadError::Io`].
    pub fn io(file: &str, source: io::Error) -> ReadError {
        match crate::lines::LineTooLong::of(&source) {
            Some(long) => ReadError::LineTooLong {
                file: file.to_string(),
                line: long.line,
                limit: long.limit,
            },
            None => ReadError::Io {
                file: file.to_string(),
                source,
            },
        }
    }
}

/// A CSV file read as named columns of `f64`, with a strictly increasing `t` column.
///
/// The number of joints `n` is that of the `q1…qn` columns (or, for a torque recording,
/// of `tau1…taun`); every joint family present (`q`, `qd`, `qdd`, `tau`) must have exactly
/// the columns `1…n`.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    file: String,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    lines: Vec<u64>,
    joints: usize,
}

impl Table {
    /// Reads the CSV file at `path`.
    ///
    /// # Errors
    ///
    /// [`ReadError`] naming the file, and the line and column where it applies.
    pub fn read_path(path: impl AsRef<Path>) -> Result<Table, ReadError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = File::open(path).map_err(|source| ReadError::Io {
            file: name.clone(),
            source,
        })?;
        Table::read(io::BufReader::new(file), &name)
    }

    /// Reads CSV from `reader`; `file` names it in errors. Cells may have surrounding spaces;
    /// numbers are anything [`f64::from_str`](core::str::FromStr) accepts. Lines are read
    /// through [`LineLimited`](crate::lines::LineLimited): one longer than
    /// [`MAX_LINE`](crate::lines::MAX_LINE) is an error.
    ///
    /// # Errors
    ///
    /// [`ReadError`] naming `file`, and the line and column where it applies.
    pub fn read<R: Read>(reader: R, file: &str) -> Result<Table, ReadError> {
        let f = || file.to_string();
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(crate::lines::LineLimited::new(reader));
        let malformed = |e: csv::Error| {
            let line = e.position().map_or(0, |p| p.line());
            match e.into_kind() {
                csv::ErrorKind::Io(source) => ReadError::io(file, source),
                csv::ErrorKind::Utf8 { err, .. } => ReadError::Malformed {
                    file: f(),
                    line,
                    message: format!("invalid UTF-8 in column {}", err.field() + 1),
                },
                kind => ReadError::Malformed {
                    file: f(),
                    line,
                    message: format!("{kind:?}"),
                },
            }
        };
        let mut records = rdr.records();
        let header = match records.next() {
            None => return Err(ReadError::Empty { file: f() }),
            Some(r) => r.map_err(malformed)?,
        };
        let names: Vec<String> = header.iter().map(str::to_string).collect();
        for (i, name) in names.iter().enumerate() {
            if name.is_empty() || names[..i].contains(name) {
                return Err(ReadError::BadColumnName {
                    file: f(),
                    column: i + 1,
                    name: name.clone(),
                });
            }
        }
        let t_index =
            names
                .iter()
                .position(|n| n == "t")
                .ok_or_else(|| ReadError::MissingColumn {
                    file: f(),
                    name: "t".into(),
                })?;
        let joints = joint_count(&names, file)?;
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        let mut lines = Vec::new();
        let mut previous: Option<f64> = None;
        for record in records {
            let record = record.map_err(malformed)?;
            let line = record.position().map_or(0, |p| p.line());
            if record.len() != names.len() {
                return Err(ReadError::Ragged {
                    file: f(),
                    line,
                    expected: names.len(),
                    found: record.len(),
                });
            }
            for (c, cell) in record.iter().enumerate() {
                let v: f64 = cell.parse().map_err(|_| ReadError::NotNumeric {
                    file: f(),
                    line,
                    column: c + 1,
                    name: names[c].clone(),
                    cell: cell.to_string(),
                })?;
                columns[c].push(v);
            }
            let t = columns[t_index][columns[t_index].len() - 1];
            if !t.is_finite() {
                return Err(ReadError::NonFiniteTime { file: f(), line, t });
            }
            if let Some(previous) = previous
                && t <= previous
            {
                return Err(ReadError::NonIncreasingTime {
                    file: f(),
                    line,
                    t,
                    previous,
                });
            }
            previous = Some(t);
            lines.push(line);
        }
        if previous.is_none() {
            return Err(ReadError::NoRows { file: f() });
        }
        Ok(Table {
            file: f(),
            names,
            columns,
            lines,
            joints,
        })
    }

    /// The file name given when reading (used in errors).
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of joints `n` (from `q1…qn`, else `tau1…taun`).
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// The number of data rows (at least 1).
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether there are no data rows (never, for a table that was read).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The 1-based file line of each data row.
    pub fn lines(&self) -> &[u64] {
        &self.lines
    }

    /// The column named `name`, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The strictly increasing `t` column.
    pub fn t(&self) -> &[f64] {
        self.column("t").unwrap_or(&[])
    }

    /// The column named `name`.
    ///
    /// # Errors
    ///
    /// [`ReadError::MissingColumn`] if it is absent.
    pub fn require(&self, name: &str) -> Result<&[f64], ReadError> {
        self.column(name).ok_or_else(|| ReadError::MissingColumn {
            file: self.file.clone(),
            name: name.to_string(),
        })
    }

    /// Checks that the table has `n` joints.
    ///
    /// # Errors
    ///
    /// [`ReadError::WrongJointCount`] otherwise.
    pub fn expect_joints(&self, n: usize) -> Result<(), ReadError> {
        if self.joints == n {
            Ok(())
        } else {
            Err(ReadError::WrongJointCount {
                file: self.file.clone(),
                expected: n,
                found: self.joints,
            })
        }
    }
}

/// The number of joints of a header: each of the families `q`, `qd`, `qdd`, `tau` present
/// must be exactly `prefix1…prefixn` with one common `n`, taken from `q` if present.
fn joint_count(names: &[String], file: &str) -> Result<usize, ReadError> {
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for prefix in ["q", "qd", "qdd", "tau"] {
        let indices: Vec<usize> = names
            .iter()
            .filter_map(|n| n.strip_prefix(prefix))
            .filter_map(|rest| {
                if rest.starts_with(|c: char| c.is_ascii_digit() && c != '0') {
                    rest.parse().ok()
                } else {
                    None
                }
            })
            .collect();
        if let Some(&max) = indices.iter().max() {
            counts.push((prefix, max));
        }
    }
    let (first, n) = match counts.first() {
        Some(&first) => first,
        None => return Err(ReadError::NoJoints { file: file.into() }),
    };
    for &(prefix, max) in &counts {
        for i in 1..=n.max(max) {
            let name = format!("{prefix}{i}");
            if !names.contains(&name) || i > n {
                // A gap, or a family longer than the first one: then name the first missing
                // column of the first family.
                let missing = if i > n { format!("{first}{i}") } else { name };
                return Err(ReadError::MissingColumn {
                    file: file.into(),
                    name: missing,
                });
            }
        }
    }
    Ok(n)
}
