//! Joint trajectories as CSV or NPY files: one row per sample, one column per joint.
//!
//! CSV: comma-separated, optional header (the first row is a header when any of its fields
//! is not a number), `#` comment lines, every row with the same number of fields, all
//! values finite. NPY: a 2-D `float64` array (C or Fortran order), rows are samples; the
//! header is checked before decoding (at most [`NPY_MAX_HEADER`] bytes, shallow nesting, a
//! shape whose value count fits in memory), and nothing is reserved beyond the data bytes.
//!
//! # References
//! - RFC 4180, "Common Format and MIME Type for CSV Files".
//! - NumPy enhancement proposal NEP 1, "A simple file format for NumPy arrays".

use super::DataError;
use nalgebra::DMatrix;
use std::io::{Read, Write};
use std::path::Path;

/// A joint trajectory: optional column names and the `T × D` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Column names from a CSV header.
    pub names: Option<Vec<String>>,
    /// Samples, one row each.
    pub data: DMatrix<f64>,
}

/// Read a CSV or NPY trajectory, chosen by the extension (`.npy` → NPY, else CSV).
pub fn read_trajectory(path: impl AsRef<Path>) -> Result<Trajectory, DataError> {
    let path = path.as_ref();
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
    {
        Ok(Trajectory {
            names: None,
            data: read_trajectory_npy(path)?,
        })
    } else {
        read_trajectory_csv(path)
    }
}

/// Read a CSV trajectory file.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::trajectory::parse_trajectory_csv;
/// let t = parse_trajectory_csv("q1,q2\n0.5,1\n0.25,2\n".as_bytes(), "demo.csv")?;
/// assert_eq!(t.names.unwrap(), ["q1", "q2"]);
/// assert_eq!(t.data[(1, 0)], 0.25);
/// # Ok(()) }
/// ```
pub fn read_trajectory_csv(path: impl AsRef<Path>) -> Result<Trajectory, DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| DataError::io(&name, e))?;
    parse_trajectory_csv(std::io::BufReader::new(f), &name)
}

/// Parse CSV trajectory text; `file` names it in errors.
pub fn parse_trajectory_csv(reader: impl Read, file: &str) -> Result<Trajectory, DataError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(reader);
    let mut names = None;
    let mut values = Vec::new();
    let mut ncols = None;
    let mut nrows = 0;
    let mut record = csv::StringRecord::new();
    let mut last_line = 0;
    loop {
        let ok = rdr.read_record(&mut record).map_err(|e| {
            let line = e.position().map_or(last_line + 1, |p| p.line() as usize);
            DataError::Syntax {
                file: file.into(),
                line,
                expected: "a CSV record".into(),
                found: e.to_string(),
            }
        })?;
        if !ok {
            break;
        }
        let line = record
            .position()
            .map_or(last_line + 1, |p| p.line() as usize);
        last_line = line;
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        if names.is_none() && ncols.is_none() && record.iter().any(|f| f.parse::<f64>().is_err()) {
            names = Some(record.iter().map(str::to_string).collect::<Vec<_>>());
            ncols = Some(record.len());
            continue;
        }
        let expected = *ncols.get_or_insert(record.len());
        if record.len() != expected {
            return Err(DataError::ChannelCount {
                file: file.into(),
                line,
                what: format!("row {}", nrows + 1),
                expected,
                found: record.len(),
            });
        }
        for (k, f) in record.iter().enumerate() {
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    return Err(DataError::NotANumber {
                        file: file.into(),
                        line,
                        column: k + 1,
                        expected: match &names {
                            Some(n) => format!("value of column {:?}", n[k]),
                            None => format!("value of column {}", k + 1),
                        },
                        found: f.to_string(),
                    });
                }
            }
        }
        nrows += 1;
    }
    let Some(d) = ncols.filter(|_| nrows > 0) else {
        return Err(DataError::UnexpectedEof {
            file: file.into(),
            line: last_line,
            expected: "at least one row of numbers".into(),
        });
    };
    Ok(Trajectory {
        names,
        data: DMatrix::from_row_slice(nrows, d, &values),
    })
}

/// Write a trajectory as CSV (header if `names` is given), values in shortest round-trip
/// form.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_trajectory_csv, write_trajectory_csv};
/// let y = nalgebra::DMatrix::from_fn(3, 2, |i, j| 0.1 * (i + 2 * j) as f64);
/// let names = vec!["q1".to_string(), "q2".to_string()];
/// let path = std::env::temp_dir().join(format!("traj-doc-{}.csv", std::process::id()));
/// write_trajectory_csv(&path, &y, Some(&names))?;
/// let t = read_trajectory_csv(&path)?;
/// assert_eq!((t.names, t.data), (Some(names), y));
/// # std::fs::remove_file(&path).unwrap();
/// # Ok(()) }
/// ```
pub fn write_trajectory_csv(
    path: impl AsRef<Path>,
    data: &DMatrix<f64>,
    names: Option<&[String]>,
) -> Result<(), DataError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| DataError::io(&file, e))?;
    write_trajectory_csv_to(std::io::BufWriter::new(f), data, names, &file)
}

/// Write CSV to any writer.
pub fn write_trajectory_csv_to(
    mut w: impl Write,
    data: &DMatrix<f64>,
    names: Option<&[String]>,
    file: &str,
) -> Result<(), DataError> {
    let io = |e| DataError::io(file, e);
    if let Some(n) = names {
        if n.len() != data.ncols() {
            return Err(DataError::Invalid(format!(
                "{} names for {} columns",
                n.len(),
                data.ncols()
            )));
        }
        if n.iter()
            .any(|s| s.contains([',', '"', '\n']) || s.parse::<f64>().is_ok())
        {
            return Err(DataError::Invalid(
                "column names must not contain commas, quotes or newlines, nor be numbers".into(),
            ));
        }
        writeln!(w, "{}", n.join(",")).map_err(io)?;
    }
    if let Some((r, c)) = super::first_non_finite(data) {
        return Err(DataError::Invalid(format!(
            "non-finite value at row {r}, column {c}"
        )));
    }
    let mut line = String::new();
    for r in 0..data.nrows() {
        line.clear();
        for c in 0..data.ncols() {
            if c > 0 {
                line.push(',');
            }
            line.push_str(&format!("{:?}", data[(r, c)]));
        }
        line.push('\n');
        w.write_all(line.as_bytes()).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Read a 2-D float64 NPY file.
pub fn read_trajectory_npy(path: impl AsRef<Path>) -> Result<DMatrix<f64>, DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| DataError::io(&name, e))?;
    parse_trajectory_npy(&bytes, &name)
}

/// Decode NPY bytes (2-D float64).
pub fn parse_trajectory_npy(bytes: &[u8], file: &str) -> Result<DMatrix<f64>, DataError> {
    let err = |reason: String| DataError::Npy {
        file: file.into(),
        reason,
    };
    let data_bytes = check_npy_header(bytes).map_err(err)?;
    let npy = npyz::NpyFile::new(bytes).map_err(|e| err(format!("not an NPY file: {e}")))?;
    let shape = npy.shape().to_vec();
    if shape.len() != 2 {
        return Err(err(format!(
            "expected a 2-D array (samples × joints), found shape {shape:?}"
        )));
    }
    let (r, c) = (shape[0] as usize, shape[1] as usize);
    let n = r
        .checked_mul(c)
        .ok_or_else(|| err(format!("shape {shape:?} has more values than memory")))?;
    let order = npy.order();
    let dtype = format!("{:?}", npy.dtype());
    let data = npy
        .data::<f64>()
        .map_err(|_| err(format!("expected dtype float64, found {dtype}")))?;
    // The header is untrusted: reserve no more than the data bytes can hold.
    let mut v = Vec::with_capacity(n.min(data_bytes / 8));
    for x in data {
        v.push(x.map_err(|e| err(format!("truncated data: {e}")))?);
    }
    if v.len() != r * c {
        return Err(err(format!("expected {} values, found {}", r * c, v.len())));
    }
    let m = match order {
        npyz::Order::C => DMatrix::from_row_slice(r, c, &v),
        npyz::Order::Fortran => DMatrix::from_column_slice(r, c, &v),
    };
    if let Some((i, j)) = super::first_non_finite(&m) {
        return Err(err(format!("non-finite value at row {i}, column {j}")));
    }
    Ok(m)
}

/// Largest NPY header accepted, in bytes (NumPy's own default limit, `max_header_size`).
pub const NPY_MAX_HEADER: usize = 10_000;

/// Checks of an NPY preamble and header made before decoding, so that a hostile header can
/// neither allocate nor overflow: magic and version, a header length within the file and at
/// most [`NPY_MAX_HEADER`] bytes, bracket nesting of at most 8 levels, and every `shape`
/// entry a tuple of integers whose product of dimensions (times 8 bytes) fits in `usize`.
/// Returns the number of bytes after the header.
fn check_npy_header(bytes: &[u8]) -> Result<usize, String> {
    if bytes.len() < 8 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not an NPY file: magic not found".into());
    }
    let (len, start) = match (bytes[6], bytes.get(8..12)) {
        (1, _) if bytes.len() >= 10 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        (2 | 3, Some(b)) => (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize, 12),
        (1..=3, _) => return Err("truncated preamble".into()),
        (v, _) => {
            return Err(format!(
                "not an NPY file: unsupported version {v}.{}",
                bytes[7]
            ));
        }
    };
    if len > NPY_MAX_HEADER {
        return Err(format!(
            "header of {len} bytes, more than the {NPY_MAX_HEADER} accepted"
        ));
    }
    let Some(header) = bytes.get(start..start + len) else {
        return Err(format!(
            "truncated header: {len} bytes announced, {} present",
            bytes.len() - start
        ));
    };
    let text = String::from_utf8_lossy(header);
    let (mut depth, mut quote) = (0usize, None);
    for ch in text.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '\'' | '"') => quote = Some(ch),
            (None, '(' | '[' | '{') => {
                depth += 1;
                if depth > 8 {
                    return Err("header nests brackets more than 8 levels deep".into());
                }
            }
            (None, ')' | ']' | '}') => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    for key in ["'shape'", "\"shape\""] {
        for (at, _) in text.match_indices(key) {
            let rest = text[at + key.len()..].trim_start();
            let Some(rest) = rest.strip_prefix(':') else {
                continue;
            };
            let rest = rest.trim_start();
            let Some(inner) = rest
                .strip_prefix(['(', '['])
                .and_then(|r| r.find([')', ']']).map(|e| &r[..e]))
            else {
                return Err("header shape is not a tuple".into());
            };
            let mut total = 8usize;
            for d in inner.split(',').map(str::trim).filter(|d| !d.is_empty()) {
                let d: usize = d
                    .parse()
                    .map_err(|_| format!("header shape entry {d:?} is not a dimension"))?;
                total = total
                    .checked_mul(d)
                    .ok_or_else(|| format!("header shape ({inner}) has more values than memory"))?;
            }
        }
    }
    Ok(bytes.len() - start - len)
}

/// Write a 2-D float64 NPY file (C order).
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// use latent_dmp::data::{read_trajectory_npy, write_trajectory_npy};
/// let y = nalgebra::DMatrix::from_fn(4, 3, |i, j| i as f64 - 0.5 * j as f64);
/// let path = std::env::temp_dir().join(format!("traj-doc-{}.npy", std::process::id()));
/// write_trajectory_npy(&path, &y)?;
/// assert_eq!(read_trajectory_npy(&path)?, y);
/// # std::fs::remove_file(&path).unwrap();
/// # Ok(()) }
/// ```
pub fn write_trajectory_npy(path: impl AsRef<Path>, data: &DMatrix<f64>) -> Result<(), DataError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| DataError::io(&file, e))?;
    write_trajectory_npy_to(std::io::BufWriter::new(f), data, &file)
}

/// Write NPY to any writer.
pub fn write_trajectory_npy_to(
    w: impl Write,
    data: &DMatrix<f64>,
    file: &str,
) -> Result<(), DataError> {
    use npyz::WriterBuilder;
    let io = |e| DataError::io(file, e);
    let mut wr = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(&[data.nrows() as u64, data.ncols() as u64])
        .writer(w)
        .begin_nd()
        .map_err(io)?;
    for r in 0..data.nrows() {
        for c in 0..data.ncols() {
            wr.push(&data[(r, c)]).map_err(io)?;
        }
    }
    wr.finish().map_err(io)
}
