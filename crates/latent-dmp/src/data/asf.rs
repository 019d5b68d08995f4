//! Reader of Acclaim skeleton files (ASF), as used by the CMU motion capture database.
//!
//! The file is read line by line. Recognised sections: `:version`, `:name`, `:units`
//! (`mass`, `length`, `angle deg|rad`), `:documentation` (skipped), `:root` (`order`,
//! `axis`, `position`, `orientation`), `:bonedata` (`begin` … `end` blocks with `id`, `name`,
//! `direction`, `length`, `axis ax ay az ORDER`, `dof`, `limits`, and the ignored `bodymass`,
//! `cofmass`) and `:hierarchy` (`begin`, lines `parent child…`, `end`). `#` starts a comment
//! line. Anything else is an error naming the line.
//!
//! Bones keep their `:bonedata` order when every parent precedes its children (true for CMU
//! files); otherwise they are ordered depth-first from the root. Bone DOFs are limited to
//! rotations (`rx ry rz`); the root accepts `TX TY TZ RX RY RZ` in any order.
//!
//! Lengths stay in ASF units in the [`Skeleton`]; [`Skeleton::forward`] converts to metres
//! with $0.0254/\text{length}$ from `:units`. Angles (`axis`, `orientation`, `limits`) are
//! converted to radians with the `:units angle`.
//!
//! # References
//! - Acclaim ASF/AMC specification (Acclaim Entertainment, 1994), as distributed with the CMU
//!   Graphics Lab Motion Capture Database, <http://mocap.cs.cmu.edu>.

use super::DataError;
use super::error::Cursor;
use super::euler::Axis;
use super::skeleton::{AngleUnit, Bone, Dof, Skeleton, Units};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

/// Read an ASF file.
///
/// ```
/// # fn main() -> Result<(), latent_dmp::data::DataError> {
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/cmu/13.asf");
/// let skel = latent_dmp::data::read_asf(path)?;
/// assert_eq!(skel.bones.len(), 31);
/// assert_eq!(skel.n_channels(), 62);
/// # Ok(()) }
/// ```
pub fn read_asf(path: impl AsRef<Path>) -> Result<Skeleton, DataError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| DataError::io(&name, e))?;
    parse_asf(std::io::BufReader::new(f), &name)
}

#[derive(PartialEq, Clone, Copy)]
enum Section {
    None,
    Units,
    Documentation,
    Root,
    BoneData,
    Hierarchy,
    Other,
}

#[derive(Default)]
struct RawBone {
    line: usize,
    id: Option<usize>,
    name: Option<String>,
    direction: Option<Vector3<f64>>,
    length: Option<f64>,
    axis: Option<(Vector3<f64>, [Axis; 3])>,
    dofs: Vec<Dof>,
    limits: Vec<(f64, f64)>,
}

fn parse_order3(cur: &Cursor, tok: &str) -> Result<[Axis; 3], DataError> {
    let axes: Option<Vec<Axis>> = tok.chars().map(Axis::from_char).collect();
    match axes {
        Some(a) if a.len() == 3 && a[0] != a[1] && a[1] != a[2] && a[0] != a[2] => {
            Ok([a[0], a[1], a[2]])
        }
        _ => Err(cur.syntax("an axis order such as XYZ", tok)),
    }
}

fn parse_vec3(cur: &Cursor, toks: &[&str], what: &str) -> Result<Vector3<f64>, DataError> {
    if toks.len() != 3 {
        return Err(cur.channel_count(what, 3, toks.len()));
    }
    let mut v = Vector3::zeros();
    for (k, t) in toks.iter().enumerate() {
        v[k] = cur.number(t, k + 2, what)?;
    }
    Ok(v)
}

/// Limit pairs on one line: `(a b)` groups, `inf`/`-inf` allowed.
fn parse_limits(cur: &Cursor, text: &str, out: &mut Vec<(f64, f64)>) -> Result<(), DataError> {
    let cleaned = text.replace(['(', ')'], " ");
    let toks: Vec<&str> = cleaned.split_whitespace().collect();
    if toks.is_empty() || !toks.len().is_multiple_of(2) {
        return Err(cur.syntax("limit pairs \"(min max)\"", text.trim()));
    }
    let num = |t: &str, k: usize| -> Result<f64, DataError> {
        match t.to_ascii_lowercase().as_str() {
            "inf" | "+inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            _ => cur.number(t, k, "a limit"),
        }
    };
    for (k, pair) in toks.chunks(2).enumerate() {
        out.push((num(pair[0], 2 * k + 1)?, num(pair[1], 2 * k + 2)?));
    }
    Ok(())
}

/// Parse an ASF file from any buffered reader; `file` names it in errors.
pub fn parse_asf(mut reader: impl BufRead, file: &str) -> Result<Skeleton, DataError> {
    let mut cur = Cursor { file, line: 0 };
    let mut buf = String::new();
    let mut section = Section::None;
    let mut name = String::new();
    let mut units = Units::default();
    let mut root_order: Option<Vec<Dof>> = None;
    let mut root_axis: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];
    let mut root_position = Vector3::zeros();
    let mut root_orientation = Vector3::zeros();
    let mut seen_root = false;
    let mut raw: Vec<RawBone> = Vec::new();
    let mut current: Option<RawBone> = None;
    let mut in_limits = false;
    let mut by_name: HashMap<String, usize> = HashMap::new();
    // hierarchy: parent of each raw bone (usize::MAX = root), children of root and bones
    let mut seen_hierarchy = false;
    let mut hierarchy_open = false;
    let mut hierarchy_closed = false;
    let mut hierarchy_end_line = 0;
    let mut parent: Vec<Option<usize>> = Vec::new();
    let mut root_children: Vec<usize> = Vec::new();
    let mut children: Vec<Vec<usize>> = Vec::new();

    loop {
        buf.clear();
        let n = reader
            .read_line(&mut buf)
            .map_err(|e| DataError::io(file, e))?;
        if n == 0 {
            break;
        }
        cur.line += 1;
        let line = buf.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        let key = toks[0];
        if let Some(sec) = key.strip_prefix(':') {
            if let Some(b) = &current {
                return Err(cur.syntax(
                    format!("\"end\" of bone block opened at line {}", b.line),
                    line,
                ));
            }
            if hierarchy_open && !hierarchy_closed {
                return Err(cur.syntax("\"end\" of the hierarchy", line));
            }
            section = match sec {
                "version" => Section::Other,
                "name" => {
                    name = toks[1..].join(" ");
                    Section::Other
                }
                "units" => Section::Units,
                "documentation" => Section::Documentation,
                "root" => {
                    seen_root = true;
                    Section::Root
                }
                "bonedata" => Section::BoneData,
                "hierarchy" => {
                    if raw.is_empty() && !seen_root {
                        return Err(cur.syntax(":root and :bonedata before :hierarchy", line));
                    }
                    seen_hierarchy = true;
                    parent = vec![None; raw.len()];
                    children = vec![Vec::new(); raw.len()];
                    Section::Hierarchy
                }
                _ => {
                    return Err(cur.syntax(
                        "a section :version, :name, :units, :documentation, :root, :bonedata or :hierarchy",
                        key,
                    ));
                }
            };
            continue;
        }
        match section {
            Section::None | Section::Other => {
                return Err(cur.syntax("a section keyword starting with ':'", line));
            }
            Section::Documentation => {}
            Section::Units => {
                if toks.len() != 2 {
                    return Err(cur.syntax("\"mass|length|angle VALUE\"", line));
                }
                match key {
                    "mass" => units.mass = cur.number(toks[1], 2, "the mass unit")?,
                    "length" => {
                        let v = cur.number(toks[1], 2, "the length unit")?;
                        if v <= 0.0 {
                            return Err(cur.syntax("a positive length unit", toks[1]));
                        }
                        units.length = v;
                    }
                    "angle" => {
                        units.angle = match toks[1].to_ascii_lowercase().as_str() {
                            "deg" | "degrees" | "degree" => AngleUnit::Degrees,
                            "rad" | "radians" | "radian" => AngleUnit::Radians,
                            _ => return Err(cur.syntax("angle unit deg or rad", toks[1])),
                        }
                    }
                    _ => return Err(cur.syntax("a unit: mass, length or angle", key)),
                }
            }
            Section::Root => match key {
                "order" => {
                    let mut dofs = Vec::new();
                    for t in &toks[1..] {
                        let d = Dof::parse(t).filter(|d| !dofs.contains(d));
                        match d {
                            Some(d) => dofs.push(d),
                            None => {
                                return Err(DataError::BadDof {
                                    file: file.into(),
                                    line: cur.line,
                                    dof: t.to_string(),
                                    expected: "distinct TX TY TZ RX RY RZ".into(),
                                });
                            }
                        }
                    }
                    root_order = Some(dofs);
                }
                "axis" => {
                    if toks.len() != 2 {
                        return Err(cur.syntax("\"axis ORDER\"", line));
                    }
                    root_axis = parse_order3(&cur, toks[1])?;
                }
                "position" => root_position = parse_vec3(&cur, &toks[1..], "root position")?,
                "orientation" => {
                    root_orientation = parse_vec3(&cur, &toks[1..], "root orientation")?
                }
                _ => return Err(cur.syntax("order, axis, position or orientation", key)),
            },
            Section::BoneData => {
                if key == "begin" {
                    if let Some(b) = &current {
                        return Err(cur.syntax(
                            format!("\"end\" of bone block opened at line {}", b.line),
                            line,
                        ));
                    }
                    current = Some(RawBone {
                        line: cur.line,
                        ..Default::default()
                    });
                    in_limits = false;
                    continue;
                }
                let Some(b) = current.as_mut() else {
                    return Err(cur.syntax("\"begin\" of a bone block", line));
                };
                if key.starts_with('(') {
                    if !in_limits {
                        return Err(cur.syntax("a bone keyword", line));
                    }
                    parse_limits(&cur, line, &mut b.limits)?;
                    continue;
                }
                in_limits = false;
                match key {
                    "id" => {
                        if toks.len() != 2 {
                            return Err(cur.syntax("\"id N\"", line));
                        }
                        b.id = Some(
                            toks[1]
                                .parse()
                                .map_err(|_| cur.syntax("an integer bone id", toks[1]))?,
                        );
                    }
                    "name" => {
                        if toks.len() != 2 {
                            return Err(cur.syntax("\"name NAME\"", line));
                        }
                        let nm = toks[1].to_string();
                        if nm == "root" || by_name.contains_key(&nm) {
                            return Err(DataError::DuplicateBone {
                                file: file.into(),
                                line: cur.line,
                                name: nm,
                            });
                        }
                        by_name.insert(nm.clone(), raw.len());
                        b.name = Some(nm);
                    }
                    "direction" => {
                        let d = parse_vec3(&cur, &toks[1..], "bone direction")?;
                        let norm = d.norm();
                        if norm == 0.0 {
                            return Err(cur.syntax("a non-zero direction", line));
                        }
                        b.direction = Some(d / norm);
                    }
                    "length" => {
                        if toks.len() != 2 {
                            return Err(cur.channel_count("bone length", 1, toks.len() - 1));
                        }
                        let l = cur.number(toks[1], 2, "bone length")?;
                        if l < 0.0 {
                            return Err(cur.syntax("a non-negative length", toks[1]));
                        }
                        b.length = Some(l);
                    }
                    "axis" => {
                        if toks.len() != 5 {
                            return Err(cur.syntax("\"axis ax ay az ORDER\"", line));
                        }
                        let v = parse_vec3(&cur, &toks[1..4], "axis angle")?;
                        b.axis = Some((v, parse_order3(&cur, toks[4])?));
                    }
                    "dof" => {
                        for t in &toks[1..] {
                            match Dof::parse(t) {
                                Some(d @ Dof::R(_)) if !b.dofs.contains(&d) => b.dofs.push(d),
                                _ => {
                                    return Err(DataError::BadDof {
                                        file: file.into(),
                                        line: cur.line,
                                        dof: t.to_string(),
                                        expected: "distinct rotations rx ry rz".into(),
                                    });
                                }
                            }
                        }
                    }
                    "limits" => {
                        in_limits = true;
                        let rest = line["limits".len()..].trim();
                        if !rest.is_empty() {
                            parse_limits(&cur, rest, &mut b.limits)?;
                        }
                    }
                    "bodymass" | "cofmass" => {}
                    "end" => {
                        let b = current.take().expect("checked above");
                        let req = |ok: bool, what: &str| {
                            if ok {
                                Ok(())
                            } else {
                                Err(cur.syntax(
                                    format!(
                                        "a {what} line in the bone block opened at line {}",
                                        b.line
                                    ),
                                    "end",
                                ))
                            }
                        };
                        req(b.name.is_some(), "name")?;
                        req(b.direction.is_some(), "direction")?;
                        req(b.length.is_some(), "length")?;
                        req(b.axis.is_some(), "axis")?;
                        if b.limits.len() != b.dofs.len() && !b.limits.is_empty() {
                            return Err(cur.channel_count(
                                format!("limits of bone {}", b.name.as_deref().unwrap_or("?")),
                                b.dofs.len(),
                                b.limits.len(),
                            ));
                        }
                        raw.push(b);
                    }
                    _ => {
                        return Err(cur.syntax(
                            "a bone keyword (id, name, direction, length, axis, dof, limits, end)",
                            key,
                        ));
                    }
                }
            }
            Section::Hierarchy => {
                if key == "begin" && !hierarchy_open {
                    hierarchy_open = true;
                    continue;
                }
                if !hierarchy_open || hierarchy_closed {
                    return Err(cur.syntax("\"begin\" of the hierarchy", line));
                }
                if key == "end" {
                    hierarchy_closed = true;
                    hierarchy_end_line = cur.line;
                    continue;
                }
                let lookup = |nm: &str| -> Result<Option<usize>, DataError> {
                    if nm == "root" {
                        return Ok(None);
                    }
                    by_name
                        .get(nm)
                        .map(|&i| Some(i))
                        .ok_or_else(|| DataError::UnknownBone {
                            file: file.into(),
                            line: cur.line,
                            name: nm.to_string(),
                        })
                };
                let p = lookup(key)?;
                if toks.len() < 2 {
                    return Err(cur.syntax("\"parent child…\"", line));
                }
                for c in &toks[1..] {
                    let Some(ci) = lookup(c)? else {
                        return Err(DataError::Hierarchy {
                            file: file.into(),
                            line: cur.line,
                            reason: "root cannot be a child".into(),
                        });
                    };
                    if parent[ci].is_some() {
                        return Err(DataError::Hierarchy {
                            file: file.into(),
                            line: cur.line,
                            reason: format!("bone {c} has two parents"),
                        });
                    }
                    if p == Some(ci) {
                        return Err(DataError::Hierarchy {
                            file: file.into(),
                            line: cur.line,
                            reason: format!("bone {c} is its own parent"),
                        });
                    }
                    parent[ci] = Some(p.map_or(usize::MAX, |x| x));
                    match p {
                        None => root_children.push(ci),
                        Some(pi) => children[pi].push(ci),
                    }
                }
            }
        }
    }
    if let Some(b) = &current {
        return Err(cur.eof(format!(
            "\"end\" of the bone block opened at line {}",
            b.line
        )));
    }
    if !seen_root {
        return Err(DataError::MissingSection {
            file: file.into(),
            section: ":root".into(),
        });
    }
    if !seen_hierarchy {
        return Err(DataError::MissingSection {
            file: file.into(),
            section: ":hierarchy".into(),
        });
    }
    if !hierarchy_closed {
        return Err(cur.eof("\"end\" of the hierarchy"));
    }
    let Some(root_order) = root_order else {
        return Err(DataError::MissingSection {
            file: file.into(),
            section: ":root order".into(),
        });
    };
    if raw.len() != parent.len() {
        return Err(cur.syntax(":bonedata before :hierarchy", ":bonedata"));
    }
    // depth-first order from the root, to check reachability (and order if needed)
    let mut dfs = Vec::with_capacity(raw.len());
    let mut stack: Vec<usize> = root_children.iter().rev().copied().collect();
    while let Some(b) = stack.pop() {
        dfs.push(b);
        stack.extend(children[b].iter().rev().copied());
    }
    if dfs.len() != raw.len() {
        let reached: std::collections::HashSet<usize> = dfs.iter().copied().collect();
        let lost = (0..raw.len()).find(|i| !reached.contains(i)).unwrap_or(0);
        return Err(DataError::Hierarchy {
            file: file.into(),
            line: hierarchy_end_line,
            reason: format!(
                "bone {} is not connected to the root",
                raw[lost].name.as_deref().unwrap_or("?")
            ),
        });
    }
    let topological = (0..raw.len()).all(|i| parent[i].is_some_and(|p| p == usize::MAX || p < i));
    let order: Vec<usize> = if topological {
        (0..raw.len()).collect()
    } else {
        dfs
    };
    let mut new_index = vec![0; raw.len()];
    for (k, &i) in order.iter().enumerate() {
        new_index[i] = k + 1;
    }
    let to_rad = |v: f64| units.angle.to_radians(v);
    let mut bones = Vec::with_capacity(raw.len() + 1);
    bones.push(Bone {
        name: "root".into(),
        id: 0,
        direction: Vector3::zeros(),
        length: 0.0,
        axis: root_orientation.map(to_rad),
        axis_order: root_axis,
        dofs: root_order,
        limits: Vec::new(),
        parent: None,
        children: root_children.iter().map(|&c| new_index[c]).collect(),
        channel_offset: 0,
    });
    for &i in &order {
        let r = &raw[i];
        let (axis, axis_order) = r.axis.expect("checked at end of block");
        bones.push(Bone {
            name: r.name.clone().expect("checked"),
            id: r.id.unwrap_or(new_index[i]),
            direction: r.direction.expect("checked"),
            length: r.length.expect("checked"),
            axis: axis.map(to_rad),
            axis_order,
            dofs: r.dofs.clone(),
            limits: r
                .limits
                .iter()
                .map(|&(a, b)| (to_rad(a), to_rad(b)))
                .collect(),
            parent: Some(match parent[i].expect("reachable") {
                usize::MAX => 0,
                p => new_index[p],
            }),
            children: children[i].iter().map(|&c| new_index[c]).collect(),
            channel_offset: 0,
        });
    }
    Skeleton::from_bones(name, units, root_position, bones)
}
