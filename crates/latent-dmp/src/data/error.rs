//! The error type of the data family: every reader, writer and conversion in [`crate::data`].
//!
//! Errors found in a file carry the file name (as given to the reader) and the 1-based line
//! number, plus what was expected and what was found, so that a message such as
//! `13_17.amc:4211: bone "lhand" has 1 value, expected 2 (its ASF dof line)` points straight at
//! the problem.
//!
//! # References
//! - Acclaim ASF/AMC file format, as documented with the CMU Graphics Lab Motion Capture
//!   Database (<http://mocap.cs.cmu.edu>).
//! - Biovision BVH format, M. Meredith and S. Maddock, "Motion capture file formats
//!   explained", University of Sheffield, 2001.

use crate::sequences::SequenceError;

/// Errors of the data family (file formats, segments, splines, pose vectors, punches).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The file could not be opened, read or written.
    #[error("{file}: input/output error: {source}")]
    Io {
        /// File name.
        file: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A token or line does not have the expected form.
    #[error("{file}:{line}: expected {expected}, found {found:?}")]
    Syntax {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What the format requires here.
        expected: String,
        /// What was found instead.
        found: String,
    },
    /// A value that should be a (finite) number is not one.
    #[error(
        "{file}:{line}: column {column}: expected a finite number ({expected}), found {found:?}"
    )]
    NotANumber {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// 1-based column (token or field index on the line).
        column: usize,
        /// What the number means.
        expected: String,
        /// The offending token.
        found: String,
    },
    /// The file ended before a required element.
    #[error("{file}:{line}: unexpected end of file, expected {expected}")]
    UnexpectedEof {
        /// File name.
        file: String,
        /// Line number of the last line read (0 for an empty file).
        line: usize,
        /// What was still required.
        expected: String,
    },
    /// A required section (e.g. `:hierarchy`, `MOTION`) is absent.
    #[error("{file}: missing section {section}")]
    MissingSection {
        /// File name.
        file: String,
        /// The section keyword.
        section: String,
    },
    /// A bone or joint name used that the skeleton does not define.
    #[error("{file}:{line}: unknown bone {name:?}")]
    UnknownBone {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The unknown name.
        name: String,
    },
    /// A bone defined twice (ASF `:bonedata`, BVH joints) or given twice in one AMC frame.
    #[error("{file}:{line}: bone {name:?} given twice")]
    DuplicateBone {
        /// File name.
        file: String,
        /// 1-based line number of the second occurrence.
        line: usize,
        /// The repeated name.
        name: String,
    },
    /// A degree-of-freedom or channel name that is not recognised or not supported.
    #[error("{file}:{line}: bad degree of freedom {dof:?} (expected {expected})")]
    BadDof {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The offending name.
        dof: String,
        /// The accepted names.
        expected: String,
    },
    /// A line has another number of values than its bone, joint or row requires.
    #[error("{file}:{line}: {what} has {found} values, expected {expected}")]
    ChannelCount {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The bone, joint or row concerned.
        what: String,
        /// Required number of values.
        expected: usize,
        /// Number found.
        found: usize,
    },
    /// An AMC frame that does not give every bone with degrees of freedom.
    #[error("{file}:{line}: frame {frame} is truncated: bone {missing:?} is missing")]
    TruncatedFrame {
        /// File name.
        file: String,
        /// 1-based line number of the frame-number line of the incomplete frame.
        line: usize,
        /// The frame number.
        frame: usize,
        /// The first missing bone.
        missing: String,
    },
    /// A frame number out of sequence, or a frame count that disagrees with the data.
    #[error("{file}:{line}: frame number {found}, expected {expected}")]
    FrameNumber {
        /// File name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// The frame number (or count) required.
        expected: usize,
        /// The one found.
        found: usize,
    },
    /// An inconsistent bone hierarchy (unknown parent, bone without parent, cycle).
    #[error("{file}:{line}: bad hierarchy: {reason}")]
    Hierarchy {
        /// File name.
        file: String,
        /// 1-based line number (0 when the problem is global, e.g. an unreachable bone).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// An NPY file that is not a 2-D float64 array, or cannot be decoded.
    #[error("{file}: {reason}")]
    Npy {
        /// File name.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A JSON description (punch set) that cannot be decoded.
    #[error("{file}: invalid JSON: {reason}")]
    Json {
        /// File name.
        file: String,
        /// Decoder message (with its line and column).
        reason: String,
    },
    /// A frame window outside the frames of a motion, or empty.
    #[error("frame window {start}..={end} is not inside the motion's frames {first}..={last}")]
    WindowOutOfRange {
        /// First frame of the window.
        start: usize,
        /// Last frame of the window.
        end: usize,
        /// First frame of the motion.
        first: usize,
        /// Last frame of the motion.
        last: usize,
    },
    /// An argument or data that violates a documented requirement.
    #[error("invalid argument: {0}")]
    Invalid(String),
    /// Building stacked sequences failed.
    #[error(transparent)]
    Sequences(#[from] SequenceError),
}

impl DataError {
    /// The 1-based line number of an error found in a file, if any.
    ///
    /// ```
    /// use latent_dmp::data::DataError;
    /// let e = DataError::UnknownBone { file: "a.amc".into(), line: 7, name: "tail".into() };
    /// assert_eq!(e.line(), Some(7));
    /// ```
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Syntax { line, .. }
            | Self::NotANumber { line, .. }
            | Self::UnexpectedEof { line, .. }
            | Self::UnknownBone { line, .. }
            | Self::DuplicateBone { line, .. }
            | Self::BadDof { line, .. }
            | Self::ChannelCount { line, .. }
            | Self::TruncatedFrame { line, .. }
            | Self::FrameNumber { line, .. }
            | Self::Hierarchy { line, .. } => Some(*line),
            _ => None,
        }
    }

    /// The file an error refers to, if any.
    pub fn file(&self) -> Option<&str> {
        match self {
            Self::Io { file, .. }
            | Self::Syntax { file, .. }
            | Self::NotANumber { file, .. }
            | Self::UnexpectedEof { file, .. }
            | Self::MissingSection { file, .. }
            | Self::UnknownBone { file, .. }
            | Self::DuplicateBone { file, .. }
            | Self::BadDof { file, .. }
            | Self::ChannelCount { file, .. }
            | Self::TruncatedFrame { file, .. }
            | Self::FrameNumber { file, .. }
            | Self::Hierarchy { file, .. }
            | Self::Npy { file, .. }
            | Self::Json { file, .. } => Some(file),
            _ => None,
        }
    }

    pub(crate) fn io(file: &str, source: std::io::Error) -> Self {
        Self::Io {
            file: file.to_string(),
            source,
        }
    }
}

/// Position in a text file being parsed: file name and current 1-based line.
#[derive(Debug, Clone)]
pub(crate) struct Cursor<'a> {
    pub file: &'a str,
    pub line: usize,
}

impl Cursor<'_> {
    pub fn syntax(&self, expected: impl Into<String>, found: impl Into<String>) -> DataError {
        DataError::Syntax {
            file: self.file.to_string(),
            line: self.line,
            expected: expected.into(),
            found: found.into(),
        }
    }

    pub fn eof(&self, expected: impl Into<String>) -> DataError {
        DataError::UnexpectedEof {
            file: self.file.to_string(),
            line: self.line,
            expected: expected.into(),
        }
    }

    /// Parse a finite `f64`; `column` is the 1-based token index on the line.
    pub fn number(&self, tok: &str, column: usize, expected: &str) -> Result<f64, DataError> {
        match tok.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.not_a_number(tok, column, expected)),
        }
    }

    pub fn not_a_number(&self, tok: &str, column: usize, expected: &str) -> DataError {
        DataError::NotANumber {
            file: self.file.to_string(),
            line: self.line,
            column,
            expected: expected.to_string(),
            found: tok.to_string(),
        }
    }

    pub fn channel_count(
        &self,
        what: impl Into<String>,
        expected: usize,
        found: usize,
    ) -> DataError {
        DataError::ChannelCount {
            file: self.file.to_string(),
            line: self.line,
            what: what.into(),
            expected,
            found,
        }
    }
}
