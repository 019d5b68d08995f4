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
    let mut p = AsfParser::new(file);
    let mut buf = String::new();
    loop {
        buf.clear();
        let n = reader
            .read_line(&mut buf)
            .map_err(|e| DataError::io(file, e))?;
        if n == 0 {
            break;
        }
        p.cur.line += 1;
        p.line(buf.trim())?;
    }
    p.finish()
}

/// The state of [`parse_asf`] between lines: the section being read, what the `:units`,
/// `:root` and `:bonedata` sections gave so far, and the hierarchy's parent links.
struct AsfParser<'a> {
    cur: Cursor<'a>,
    section: Section,
    name: String,
    units: Units,
    root_order: Option<Vec<Dof>>,
    root_axis: [Axis; 3],
    root_position: Vector3<f64>,
    root_orientation: Vector3<f64>,
    seen_root: bool,
    /// Closed bone blocks, in file order.
    raw: Vec<RawBone>,
    /// The bone block being read.
    current: Option<RawBone>,
    /// The previous line was `limits` or a limit pair, so `(a b)` lines continue it.
    in_limits: bool,
    by_name: HashMap<String, usize>,
    seen_hierarchy: bool,
    hierarchy_open: bool,
    hierarchy_closed: bool,
    hierarchy_end_line: usize,
    /// Parent of each raw bone (`usize::MAX`: the root), once the hierarchy names it.
    parent: Vec<Option<usize>>,
    root_children: Vec<usize>,
    children: Vec<Vec<usize>>,
}

impl<'a> AsfParser<'a> {
    fn new(file: &'a str) -> Self {
        Self {
            cur: Cursor { file, line: 0 },
            section: Section::None,
            name: String::new(),
            units: Units::default(),
            root_order: None,
            root_axis: [Axis::X, Axis::Y, Axis::Z],
            root_position: Vector3::zeros(),
            root_orientation: Vector3::zeros(),
            seen_root: false,
            raw: Vec::new(),
            current: None,
            in_limits: false,
            by_name: HashMap::new(),
            seen_hierarchy: false,
            hierarchy_open: false,
            hierarchy_closed: false,
            hierarchy_end_line: 0,
            parent: Vec::new(),
            root_children: Vec::new(),
            children: Vec::new(),
        }
    }

    /// One trimmed line.
    fn line(&mut self, line: &str) -> Result<(), DataError> {
        if line.is_empty() || line.starts_with('#') {
            return Ok(());
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        if let Some(sec) = toks[0].strip_prefix(':') {
            return self.section_keyword(sec, &toks, line);
        }
        match self.section {
            Section::None | Section::Other => {
                Err(self.cur.syntax("a section keyword starting with ':'", line))
            }
            Section::Documentation => Ok(()),
            Section::Units => self.units_line(&toks, line),
            Section::Root => self.root_line(&toks, line),
            Section::BoneData => self.bone_line(&toks, line),
            Section::Hierarchy => self.hierarchy_line(&toks, line),
        }
    }

    /// A `:section` line (`sec` without the colon).
    fn section_keyword(&mut self, sec: &str, toks: &[&str], line: &str) -> Result<(), DataError> {
        let cur = &self.cur;
        if let Some(b) = &self.current {
            return Err(cur.syntax(
                format!("\"end\" of bone block opened at line {}", b.line),
                line,
            ));
        }
        if self.hierarchy_open && !self.hierarchy_closed {
            return Err(cur.syntax("\"end\" of the hierarchy", line));
        }
        self.section = match sec {
            "version" => Section::Other,
            "name" => {
                self.name = toks[1..].join(" ");
                Section::Other
            }
            "units" => Section::Units,
            "documentation" => Section::Documentation,
            "root" => {
                self.seen_root = true;
                Section::Root
            }
            "bonedata" => Section::BoneData,
            "hierarchy" => {
                if self.raw.is_empty() && !self.seen_root {
                    return Err(cur.syntax(":root and :bonedata before :hierarchy", line));
                }
                self.seen_hierarchy = true;
                self.parent = vec![None; self.raw.len()];
                self.children = vec![Vec::new(); self.raw.len()];
                Section::Hierarchy
            }
            _ => {
                return Err(cur.syntax(
                    "a section :version, :name, :units, :documentation, :root, :bonedata or :hierarchy",
                    toks[0],
                ));
            }
        };
        Ok(())
    }

    /// A `mass|length|angle VALUE` line of `:units`.
    fn units_line(&mut self, toks: &[&str], line: &str) -> Result<(), DataError> {
        let cur = &self.cur;
        if toks.len() != 2 {
            return Err(cur.syntax("\"mass|length|angle VALUE\"", line));
        }
        match toks[0] {
            "mass" => self.units.mass = cur.number(toks[1], 2, "the mass unit")?,
            "length" => {
                let v = cur.number(toks[1], 2, "the length unit")?;
                if v <= 0.0 {
                    return Err(cur.syntax("a positive length unit", toks[1]));
                }
                self.units.length = v;
            }
            "angle" => {
                self.units.angle = match toks[1].to_ascii_lowercase().as_str() {
                    "deg" | "degrees" | "degree" => AngleUnit::Degrees,
                    "rad" | "radians" | "radian" => AngleUnit::Radians,
                    _ => return Err(cur.syntax("angle unit deg or rad", toks[1])),
                }
            }
            key => return Err(cur.syntax("a unit: mass, length or angle", key)),
        }
        Ok(())
    }

    /// An `order`, `axis`, `position` or `orientation` line of `:root`.
    fn root_line(&mut self, toks: &[&str], line: &str) -> Result<(), DataError> {
        let cur = &self.cur;
        match toks[0] {
            "order" => {
                let mut dofs = Vec::new();
                for t in &toks[1..] {
                    match Dof::parse(t).filter(|d| !dofs.contains(d)) {
                        Some(d) => dofs.push(d),
                        None => {
                            return Err(DataError::BadDof {
                                file: cur.file.into(),
                                line: cur.line,
                                dof: t.to_string(),
                                expected: "distinct TX TY TZ RX RY RZ".into(),
                            });
                        }
                    }
                }
                self.root_order = Some(dofs);
            }
            "axis" => {
                if toks.len() != 2 {
                    return Err(cur.syntax("\"axis ORDER\"", line));
                }
                self.root_axis = parse_order3(cur, toks[1])?;
            }
            "position" => self.root_position = parse_vec3(cur, &toks[1..], "root position")?,
            "orientation" => {
                self.root_orientation = parse_vec3(cur, &toks[1..], "root orientation")?
            }
            key => return Err(cur.syntax("order, axis, position or orientation", key)),
        }
        Ok(())
    }

    /// A line of `:bonedata`: `begin`, a bone keyword, a continued limit pair, or `end`.
    fn bone_line(&mut self, toks: &[&str], line: &str) -> Result<(), DataError> {
        let cur = &self.cur;
        let key = toks[0];
        if key == "begin" {
            if let Some(b) = &self.current {
                return Err(cur.syntax(
                    format!("\"end\" of bone block opened at line {}", b.line),
                    line,
                ));
            }
            self.current = Some(RawBone {
                line: cur.line,
                ..Default::default()
            });
            self.in_limits = false;
            return Ok(());
        }
        if key == "end" {
            self.in_limits = false;
            return self.bone_end(line);
        }
        let Some(b) = self.current.as_mut() else {
            return Err(cur.syntax("\"begin\" of a bone block", line));
        };
        if key.starts_with('(') {
            if !self.in_limits {
                return Err(cur.syntax("a bone keyword", line));
            }
            return parse_limits(cur, line, &mut b.limits);
        }
        self.in_limits = false;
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
                if nm == "root" || self.by_name.contains_key(&nm) {
                    return Err(DataError::DuplicateBone {
                        file: cur.file.into(),
                        line: cur.line,
                        name: nm,
                    });
                }
                self.by_name.insert(nm.clone(), self.raw.len());
                b.name = Some(nm);
            }
            "direction" => {
                let d = parse_vec3(cur, &toks[1..], "bone direction")?;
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
                let v = parse_vec3(cur, &toks[1..4], "axis angle")?;
                b.axis = Some((v, parse_order3(cur, toks[4])?));
            }
            "dof" => {
                for t in &toks[1..] {
                    match Dof::parse(t) {
                        Some(d @ Dof::R(_)) if !b.dofs.contains(&d) => b.dofs.push(d),
                        _ => {
                            return Err(DataError::BadDof {
                                file: cur.file.into(),
                                line: cur.line,
                                dof: t.to_string(),
                                expected: "distinct rotations rx ry rz".into(),
                            });
                        }
                    }
                }
            }
            "limits" => {
                self.in_limits = true;
                let rest = line["limits".len()..].trim();
                if !rest.is_empty() {
                    parse_limits(cur, rest, &mut b.limits)?;
                }
            }
            "bodymass" | "cofmass" => {}
            _ => {
                return Err(cur.syntax(
                    "a bone keyword (id, name, direction, length, axis, dof, limits, end)",
                    key,
                ));
            }
        }
        Ok(())
    }

    /// The `end` of a bone block: every required line was given, and the limits match the
    /// DOFs.
    fn bone_end(&mut self, line: &str) -> Result<(), DataError> {
        let cur = &self.cur;
        let Some(b) = self.current.take() else {
            return Err(cur.syntax("\"begin\" of a bone block", line));
        };
        let req = |ok: bool, what: &str| {
            if ok {
                Ok(())
            } else {
                Err(cur.syntax(
                    format!("a {what} line in the bone block opened at line {}", b.line),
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
        self.raw.push(b);
        Ok(())
    }

    /// A line of `:hierarchy`: `begin`, `parent child…` or `end`.
    fn hierarchy_line(&mut self, toks: &[&str], line: &str) -> Result<(), DataError> {
        let cur = &self.cur;
        let key = toks[0];
        if key == "begin" && !self.hierarchy_open {
            self.hierarchy_open = true;
            return Ok(());
        }
        if !self.hierarchy_open || self.hierarchy_closed {
            return Err(cur.syntax("\"begin\" of the hierarchy", line));
        }
        if key == "end" {
            self.hierarchy_closed = true;
            self.hierarchy_end_line = cur.line;
            return Ok(());
        }
        let by_name = &self.by_name;
        let lookup = |nm: &str| -> Result<Option<usize>, DataError> {
            if nm == "root" {
                return Ok(None);
            }
            by_name
                .get(nm)
                .map(|&i| Some(i))
                .ok_or_else(|| DataError::UnknownBone {
                    file: cur.file.into(),
                    line: cur.line,
                    name: nm.to_string(),
                })
        };
        let hierarchy = |reason: String| DataError::Hierarchy {
            file: cur.file.into(),
            line: cur.line,
            reason,
        };
        let p = lookup(key)?;
        if toks.len() < 2 {
            return Err(cur.syntax("\"parent child…\"", line));
        }
        for c in &toks[1..] {
            let Some(ci) = lookup(c)? else {
                return Err(hierarchy("root cannot be a child".into()));
            };
            if self.parent[ci].is_some() {
                return Err(hierarchy(format!("bone {c} has two parents")));
            }
            if p == Some(ci) {
                return Err(hierarchy(format!("bone {c} is its own parent")));
            }
            self.parent[ci] = Some(p.map_or(usize::MAX, |x| x));
            match p {
                None => self.root_children.push(ci),
                Some(pi) => self.children[pi].push(ci),
            }
        }
        Ok(())
    }

    /// At the end of the file: every section was complete, every bone is connected to the
    /// root; the skeleton, bones in a parent-first order.
    fn finish(self) -> Result<Skeleton, DataError> {
        let cur = &self.cur;
        let file = cur.file;
        if let Some(b) = &self.current {
            return Err(cur.eof(format!(
                "\"end\" of the bone block opened at line {}",
                b.line
            )));
        }
        let missing = |section: &str| DataError::MissingSection {
            file: file.into(),
            section: section.into(),
        };
        if !self.seen_root {
            return Err(missing(":root"));
        }
        if !self.seen_hierarchy {
            return Err(missing(":hierarchy"));
        }
        if !self.hierarchy_closed {
            return Err(cur.eof("\"end\" of the hierarchy"));
        }
        let Some(root_order) = self.root_order.clone() else {
            return Err(missing(":root order"));
        };
        if self.raw.len() != self.parent.len() {
            return Err(cur.syntax(":bonedata before :hierarchy", ":bonedata"));
        }
        let order = self.parent_first_order()?;
        let raw = &self.raw;
        let mut new_index = vec![0; raw.len()];
        for (k, &i) in order.iter().enumerate() {
            new_index[i] = k + 1;
        }
        let to_rad = |v: f64| self.units.angle.to_radians(v);
        let mut bones = Vec::with_capacity(raw.len() + 1);
        bones.push(Bone {
            name: "root".into(),
            id: 0,
            direction: Vector3::zeros(),
            length: 0.0,
            axis: self.root_orientation.map(to_rad),
            axis_order: self.root_axis,
            dofs: root_order,
            limits: Vec::new(),
            parent: None,
            children: self.root_children.iter().map(|&c| new_index[c]).collect(),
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
                parent: Some(match self.parent[i].expect("reachable") {
                    usize::MAX => 0,
                    p => new_index[p],
                }),
                children: self.children[i].iter().map(|&c| new_index[c]).collect(),
                channel_offset: 0,
            });
        }
        Skeleton::from_bones(self.name, self.units, self.root_position, bones)
    }

    /// The raw bones' order in the skeleton: the file's when every parent precedes its
    /// children, else depth-first from the root. An error names a bone the root does not
    /// reach.
    fn parent_first_order(&self) -> Result<Vec<usize>, DataError> {
        let raw = &self.raw;
        let mut dfs = Vec::with_capacity(raw.len());
        let mut stack: Vec<usize> = self.root_children.iter().rev().copied().collect();
        while let Some(b) = stack.pop() {
            dfs.push(b);
            stack.extend(self.children[b].iter().rev().copied());
        }
        if dfs.len() != raw.len() {
            let reached: std::collections::HashSet<usize> = dfs.iter().copied().collect();
            let lost = (0..raw.len()).find(|i| !reached.contains(i)).unwrap_or(0);
            return Err(DataError::Hierarchy {
                file: self.cur.file.into(),
                line: self.hierarchy_end_line,
                reason: format!(
                    "bone {} is not connected to the root",
                    raw[lost].name.as_deref().unwrap_or("?")
                ),
            });
        }
        let parent = &self.parent;
        let topological =
            (0..raw.len()).all(|i| parent[i].is_some_and(|p| p == usize::MAX || p < i));
        Ok(if topological {
            (0..raw.len()).collect()
        } else {
            dfs
        })
    }
}
