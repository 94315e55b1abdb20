//! The error type.

use std::path::PathBuf;

use armdyn_model::seconds_apart;

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    /// The output path's extension names no format this picture can be written as.
    #[error("{}: unsupported output extension (expected {expected})", path.display())]
    UnsupportedExtension {
        /// The output path.
        path: PathBuf,
        /// The extensions that would work, e.g. `".png or .svg"`.
        expected: &'static str,
    },
    /// Something that must hold data holds none.
    #[error("nothing to draw: {0} is empty")]
    Empty(String),
    /// A series does not have one value per time sample.
    #[error("{series}: {found} values, but the time axis has {expected}")]
    LengthMismatch {
        /// Which series (with its panel).
        series: String,
        /// Number of time samples.
        expected: usize,
        /// Number of values in the series.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("{series}: value {index} is not finite ({value})")]
    NonFinite {
        /// Which series, path or frame.
        series: String,
        /// Index of the value inside it.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A value is too large to draw (magnitude above 1e300).
    #[error("{series}: value {index} ({value:e}) is too large to draw (limit 1e300)")]
    TooLarge {
        /// Which series, path or frame.
        series: String,
        /// Index of the value inside it.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Animation frame times must increase strictly.
    #[error(
        "frame {index}: time {} s does not come after the previous frame's {} s",
        seconds_apart(*time, *previous)[0],
        seconds_apart(*time, *previous)[1]
    )]
    TimeNotIncreasing {
        /// Index of the offending frame.
        index: usize,
        /// Its time.
        time: f64,
        /// The previous frame's time.
        previous: f64,
    },
    /// Every animation frame must have the same number of points.
    #[error("frame {index}: {found} points, but frame 0 has {expected}")]
    ChainMismatch {
        /// Index of the offending frame.
        index: usize,
        /// Points in frame 0.
        expected: usize,
        /// Points in this frame.
        found: usize,
    },
    /// A frame index past the last frame.
    #[error("frame {index} does not exist: the animation has {count} frames")]
    FrameOutOfRange {
        /// The index asked for.
        index: usize,
        /// Number of frames.
        count: usize,
    },
    /// An option is out of its range.
    #[error("invalid {name}: {reason}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The image encoder failed.
    #[error("{target}: encoding failed: {message}")]
    Encode {
        /// The file, or "output stream".
        target: String,
        /// The encoder's message.
        message: String,
    },
    /// The drawing library failed.
    #[error("drawing failed: {0}")]
    Backend(String),
    /// The embedded font could not be loaded.
    #[error("the embedded font could not be loaded")]
    Font,
}

/// Turns a drawing-library error into a [`DrawError::Backend`].
pub(crate) fn backend<E: std::fmt::Display>(e: E) -> DrawError {
    DrawError::Backend(e.to_string())
}
