//! One error type for the whole crate, so the CLI can print any failure as a
//! single sentence that says what went wrong, where, and what to do about it.

use std::path::PathBuf;

/// Everything that can go wrong while reading, measuring or fitting.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The series is too short for a two-segment fit.
    #[error(
        "only {n} data points; the two-segment fit needs at least {min} \
         (3 on each side of the crossover plus the crossover): record more frames"
    )]
    TooFewPoints { n: usize, min: usize },

    /// Times and areas differ in length.
    #[error("{times} times but {areas} areas: give one area per time")]
    LengthMismatch { times: usize, areas: usize },

    /// An area of zero or less has no logarithm.
    #[error(
        "data row {row}: area is {value}, but areas must be > 0 (ln(area) is fitted); \
         remove the row or fix the segmentation"
    )]
    NonPositiveArea { row: usize, value: f64 },

    /// A constant or shrinking area: no doubling time, no break.
    #[error(
        "the area does not grow (slope of ln area {line_rate:.3e} per time unit over the series, {pre_rate:.3e} before the fitted crossover): a constant or shrinking area has no doubling time; check that the area column and the time order are right"
    )]
    NotGrowing { line_rate: f64, pre_rate: f64 },

    /// A NaN or infinite value.
    #[error("data row {row}: {column} is {value}, not a finite number; fix or remove the row")]
    NotFinite {
        row: usize,
        column: &'static str,
        value: f64,
    },

    /// Times must increase strictly.
    #[error(
        "data row {row}: time {time} comes after {previous}; sort the rows by time \
         (times must increase strictly)"
    )]
    UnsortedTime {
        row: usize,
        time: f64,
        previous: f64,
    },

    /// The same time twice.
    #[error(
        "data row {row}: time {time} repeats the previous row; remove the duplicate \
         (times must increase strictly)"
    )]
    DuplicateTime { row: usize, time: f64 },

    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// A CSV file is malformed or a column is missing.
    #[error("{}: {message}", path.display())]
    Csv { path: PathBuf, message: String },

    /// An error found in a particular file (wraps a series error with its file). Its message
    /// already holds the inner one, so it is not also a `source` (printed twice otherwise).
    #[error("{}: {inner}", path.display())]
    InFile {
        path: PathBuf,
        inner: Box<AnalysisError>,
    },

    /// The input folder holds no frames.
    #[error(
        "{}: no image frames found (expected .png, .tif or .tiff files); \
         point --input at the folder of frames or at a multi-page TIFF",
        path.display()
    )]
    NoFrames { path: PathBuf },

    /// A file could not be decoded as an image.
    #[error("{}: cannot be read as an image ({message}); remove or replace this file", path.display())]
    BadImage { path: PathBuf, message: String },

    /// Frames of one series must share a size.
    #[error(
        "{}: frame is {got_w}x{got_h} px but the first frame is {want_w}x{want_h} px; \
         all frames of a series must have the same size",
        path.display()
    )]
    SizeMismatch {
        path: PathBuf,
        got_w: u32,
        got_h: u32,
        want_w: u32,
        want_h: u32,
    },

    /// Thresholding left nothing to measure.
    #[error(
        "{}: no colony pixels after thresholding at level {level}; check --polarity \
         or give --threshold",
        path.display()
    )]
    NoColony { path: PathBuf, level: u16 },

    /// The figure could not be drawn.
    #[error("{}: cannot draw the figure ({message})", path.display())]
    Plot { path: PathBuf, message: String },

    /// A bad option value.
    #[error("{0}")]
    InvalidArgument(String),
}

impl AnalysisError {
    /// Attach a file name to an error that does not name one yet.
    pub fn in_file(self, path: impl Into<PathBuf>) -> Self {
        AnalysisError::InFile {
            path: path.into(),
            inner: Box::new(self),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        AnalysisError::Io {
            path: path.into(),
            source,
        }
    }
}
