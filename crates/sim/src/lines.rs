//! Line-by-line input with a bound on the length of a line, so that a file or stream without
//! newlines (`/dev/zero`, a corrupted recording) ends the read with an error naming the line
//! instead of being held in memory whole.
//!
//! [`LineLimited`] wraps any reader; every reader of line-oriented input (CSV tables, batch
//! files, excitation recordings, `armdyn eval`'s JSON lines) goes through it with the same
//! limit, [`MAX_LINE`].

use std::io::{self, Read};

use thiserror::Error;

/// The longest line read, in bytes, its newline not counted: 1 MiB (a row of a hundred joints'
/// states takes about 8 kB).
pub const MAX_LINE: usize = 1 << 20;

/// A line longer than the limit: what a [`LineLimited`] reader fails with (inside an
/// [`io::Error`] of kind [`io::ErrorKind::InvalidData`]; [`LineTooLong::of`] finds it).
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
#[error("line {line}: longer than {limit} bytes without a newline")]
pub struct LineTooLong {
    /// The 1-based number of the line.
    pub line: u64,
    /// The limit, bytes.
    pub limit: usize,
}

impl LineTooLong {
    /// The [`LineTooLong`] an I/O error carries, if it is one.
    pub fn of(error: &io::Error) -> Option<LineTooLong> {
        error.get_ref()?.downcast_ref::<LineTooLong>().copied()
    }
}

/// A reader that fails once a line grows beyond `limit` bytes without a newline.
///
/// Every byte before the long line's overflow is passed on (so the lines before it can be
/// answered); the read after fails with [`LineTooLong`] and so does every read after that.
#[derive(Debug)]
pub struct LineLimited<R> {
    inner: R,
    limit: usize,
    /// Bytes since the last newline.
    run: usize,
    /// Newlines seen.
    newlines: u64,
    /// The line that overflowed, once one has.
    failed: Option<LineTooLong>,
}

impl<R: Read> LineLimited<R> {
    /// `inner` with lines of at most [`MAX_LINE`] bytes.
    pub fn new(inner: R) -> Self {
        LineLimited::with_limit(inner, MAX_LINE)
    }

    /// `inner` with lines of at most `limit` bytes.
    pub fn with_limit(inner: R, limit: usize) -> Self {
        LineLimited {
            inner,
            limit,
            run: 0,
            newlines: 0,
            failed: None,
        }
    }
}

impl<R: Read> Read for LineLimited<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if let Some(e) = self.failed {
            return Err(io::Error::new(io::ErrorKind::InvalidData, e));
        }
        let n = self.inner.read(buf)?;
        for (i, &b) in buf[..n].iter().enumerate() {
            if b == b'\n' {
                self.newlines += 1;
                self.run = 0;
            } else {
                self.run += 1;
                if self.run > self.limit {
                    let e = LineTooLong {
                        line: self.newlines + 1,
                        limit: self.limit,
                    };
                    self.failed = Some(e);
                    return if i > 0 {
                        Ok(i)
                    } else {
                        Err(io::Error::new(io::ErrorKind::InvalidData, e))
                    };
                }
            }
        }
        Ok(n)
    }
}

/// The text of the file at `path`, read through [`LineLimited`].
///
/// # Errors
///
/// [`ReadError::Io`](crate::ReadError::Io) if it cannot be opened or read (or is not UTF-8),
/// [`ReadError::LineTooLong`](crate::ReadError::LineTooLong) at a line longer than
/// [`MAX_LINE`].
pub fn read_text(path: &std::path::Path) -> Result<String, crate::ReadError> {
    let file = path.display().to_string();
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| LineLimited::new(f).read_to_string(&mut text))
        .map_err(|e| crate::ReadError::io(&file, e))?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{BufRead, BufReader};

    #[test]
    fn lines_up_to_the_limit_pass_and_a_longer_one_fails_naming_it() {
        let text = b"abcd\nabcde\nabcdef\nlater\n";
        let mut lines = BufReader::with_capacity(3, LineLimited::with_limit(&text[..], 5)).lines();
        assert_eq!(lines.next().unwrap().unwrap(), "abcd");
        assert_eq!(lines.next().unwrap().unwrap(), "abcde");
        let e = lines.next().unwrap().unwrap_err();
        assert_eq!(LineTooLong::of(&e), Some(LineTooLong { line: 3, limit: 5 }));
        assert_eq!(
            e.to_string(),
            "line 3: longer than 5 bytes without a newline"
        );
        // Nothing after the long line is read.
        assert!(lines.next().unwrap().is_err());
    }

    #[test]
    fn an_endless_line_stops_at_the_limit() {
        let mut zeros = LineLimited::new(io::repeat(0));
        let mut sink = Vec::new();
        let e = zeros.read_to_end(&mut sink).unwrap_err();
        assert_eq!(LineTooLong::of(&e).map(|l| l.line), Some(1));
        assert_eq!(sink.len(), MAX_LINE);
        assert!(LineTooLong::of(&io::Error::other("x")).is_none());
    }
}
