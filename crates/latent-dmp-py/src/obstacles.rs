//! Obstacles as Python gives them (``obstacles=``: ``(x, y, z, r)`` tuples or an ``(n, 4)``
//! array; ``scene=``: a dict in the scene file's layout; ``point=``: a task point's name),
//! turned into the library's coupling by [`latent_dmp::pipeline::adapt::coupling_of`], the
//! function the command line uses.

use crate::convert::{to_matrix, value_error};
use latent_dmp::pipeline::SpeedLimit;
use latent_dmp::pipeline::adapt::coupling_of;
use latent_dmp::pipeline::coupling::{Coupling, Scene, TaskPoint};
use latent_dmp::pipeline::retime::AccelerationLimit;
use pyo3::prelude::*;

/// Obstacle rows `[x, y, z, r]` of `obstacles=` (`None` or an empty sequence: none).
pub fn obstacle_rows(obstacles: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Vec<f64>>> {
    let Some(o) = obstacles else {
        return Ok(Vec::new());
    };
    if o.len().ok() == Some(0) {
        return Ok(Vec::new());
    }
    let m = to_matrix(o, "obstacles")?;
    if m.ncols() != 4 {
        return Err(value_error(format!(
            "obstacles: expected rows (x, y, z, radius) of 4 numbers, found {} per row",
            m.ncols()
        )));
    }
    Ok((0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect())
}

/// The scene of `scene=` (a dict, as a scene file's JSON).
fn scene_of(scene: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Scene>> {
    let Some(s) = scene else {
        return Ok(None);
    };
    let text: String = s
        .py()
        .import("json")?
        .call_method1("dumps", (s,))
        .map_err(|e| value_error(format!("scene: {}", e.value(s.py()))))?
        .extract()?;
    Scene::from_json(&text)
        .map(Some)
        .map_err(|e| value_error(e.to_string()))
}

/// The coupling of the keyword arguments (`None`: none given).
pub fn coupling_kwargs(
    obstacles: Option<&Bound<'_, PyAny>>,
    scene: Option<&Bound<'_, PyAny>>,
    point: Option<&str>,
) -> PyResult<Option<Coupling>> {
    let rows = obstacle_rows(obstacles)?;
    coupling_of(&rows, scene_of(scene)?, point.map(TaskPoint::named))
        .map_err(|e| value_error(e.to_string()))
}

/// The ``speed_limit`` keyword: ``None`` or ``"demonstrated"`` (the default envelope),
/// ``"off"``, or a factor > 0 on the demonstrated speeds.
pub fn speed_limit_kwarg(v: Option<&Bound<'_, PyAny>>) -> PyResult<SpeedLimit> {
    limit_kwarg(v, "speed_limit")
}

/// The ``acceleration_limit`` keyword: ``None`` or ``"demonstrated"`` (the default),
/// ``"off"``, or a factor > 0 on the demonstrated accelerations.
pub fn acceleration_limit_kwarg(v: Option<&Bound<'_, PyAny>>) -> PyResult<AccelerationLimit> {
    limit_kwarg(v, "acceleration_limit")
}

/// A limit keyword `name`: `None` (the default), a factor, or the limit's text, parsed and
/// checked by the library's `FromStr` (a float goes through its shortest exact text).
fn limit_kwarg<T>(v: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<T>
where
    T: std::str::FromStr<Err = latent_dmp::pipeline::PipelineError> + Default,
{
    let Some(v) = v else {
        return Ok(T::default());
    };
    let text = match v.extract::<f64>() {
        Ok(factor) => factor.to_string(),
        Err(_) => v.extract::<String>().map_err(|_| {
            value_error(format!(
                "{name} {v}: expected \"demonstrated\", \"off\" or a factor > 0"
            ))
        })?,
    };
    text.parse::<T>().map_err(|e| value_error(e.to_string()))
}
