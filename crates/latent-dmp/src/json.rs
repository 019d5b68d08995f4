//! Checks of JSON model files made before decoding them.
//!
//! nalgebra serialises a matrix as `[data, nrows, ncols]` and, when decoding, compares
//! `nrows * ncols` with the length of `data` without guarding the product: a file claiming
//! $2^{32} \times 2^{32}$ entries over an empty `data` overflows (a panic with overflow
//! checks, a matrix whose shape disagrees with its storage without). [`check_matrix_shapes`]
//! rejects every such triple, naming its place in the document, before the typed decoding
//! runs; afterwards nalgebra's own length check is exact.
//!
//! # References
//! - nalgebra `VecStorage` serde layout (`src/base/vec_storage.rs`).
//! - RFC 8259, "The JavaScript Object Notation (JSON) Data Interchange Format".

use serde_json::Value;

/// Reject any `[array, rows, cols]` triple whose `rows × cols` overflows `usize`; the error
/// names the JSON path (e.g. `posterior.kinv`).
pub(crate) fn check_matrix_shapes(v: &Value) -> Result<(), String> {
    let mut path = Vec::new();
    walk(v, &mut path)
}

fn walk(v: &Value, path: &mut Vec<String>) -> Result<(), String> {
    match v {
        Value::Array(items) => {
            if let [Value::Array(_), Value::Number(r), c] = &items[..] {
                let cols = match c {
                    Value::Number(c) => c.as_u64(),
                    _ => Some(1),
                };
                if let (Some(r), Some(c)) = (r.as_u64(), cols)
                    && r.checked_mul(c)
                        .and_then(|n| usize::try_from(n).ok())
                        .is_none()
                {
                    let at = if path.is_empty() {
                        "the top level".to_string()
                    } else {
                        path.join(".")
                    };
                    return Err(format!(
                        "matrix at {at} claims {r} x {c} entries, more than memory holds"
                    ));
                }
            }
            for (k, item) in items.iter().enumerate() {
                path.push(k.to_string());
                walk(item, path)?;
                path.pop();
            }
            Ok(())
        }
        Value::Object(map) => {
            for (k, item) in map {
                path.push(k.clone());
                walk(item, path)?;
                path.pop();
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_shape_is_named() {
        let v: Value =
            serde_json::from_str(r#"{"a": {"m": [[], 4294967296, 4294967296]}}"#).unwrap();
        let e = check_matrix_shapes(&v).unwrap_err();
        assert!(e.contains("a.m"), "{e}");
        let ok: Value =
            serde_json::from_str(r#"{"m": [[1.0, 2.0], 2, 1], "v": [[1.0], 1, null]}"#).unwrap();
        assert!(check_matrix_shapes(&ok).is_ok());
    }
}
