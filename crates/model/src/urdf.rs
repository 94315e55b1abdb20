//! URDF import: the serial chain from a root link to a tip link of a URDF
//! robot, as a [`SpatialModel`].
//!
//! Read: `<robot name>`, `<link name>` with `<inertial>` (`<origin xyz rpy>`,
//! `<mass value>`, `<inertia ixx iyy izz ixy ixz iyz>`), and `<joint name
//! type>` with `<parent link>`, `<child link>`, `<origin xyz rpy>`, `<axis
//! xyz>` (default `1 0 0`), `<limit lower upper velocity effort>` and
//! `<dynamics damping>`. Everything else (visual, collision, meshes,
//! materials, gazebo, transmission) is ignored.
//!
//! * The inertial frame is rotated into the link frame: with `R` the
//!   inertial origin's rotation, `c = xyz` and `I_link = R · I · Rᵀ`.
//! * A link without `<inertial>`, or with mass 0 and a zero tensor, is a
//!   massless frame (with a note).
//! * `fixed` joints are merged into their parent link
//!   ([`SpatialModel::merge_fixed`]); a fixed tool frame at the end becomes
//!   the model's `tip`.
//! * `revolute`, `continuous` and `prismatic` joints are kept; `floating`
//!   and `planar` joints, `<mimic>`, links with two parents and loops are
//!   refused with the element's line.
//! * The chain runs from the root (by default the unique link that is no
//!   joint's child) to the tip (by default the unique leaf below the root;
//!   required when the tree branches).
//! * Side branches (subtrees hanging off a link of the chain) are rigid
//!   payload of that link, merged into it like a fixed joint (masses add,
//!   the centre of mass is the weighted mean, inertias are rotated, `R I Rᵀ`,
//!   and moved by Steiner's theorem), as every URDF consumer merges
//!   fixed-joint subtrees. A movable joint in a side branch (a finger joint)
//!   is locked at q = 0, its frame its `<origin>` (or at the position
//!   [`Selection::locked_at`] gives), as Pinocchio's `buildReducedModel`
//!   does at a reference configuration
//!   ([`SideBranches::Lock`], with a note), or the subtree behind it is left
//!   out ([`SideBranches::Drop`], the note says how much mass). Subtrees of
//!   the root belong to the fixed base and do not enter the dynamics.
//! * Every number is bounded as in the model files (magnitude at most
//!   [`crate::MAX_VALUE`], non-zero ones at least [`crate::MIN_VALUE`]),
//!   with the same message naming the element; files nesting elements
//!   deeper than [`MAX_XML_DEPTH`] are refused at the first such element.
//! * UR convention: when the root has a child `base` turned by π about z (as
//!   in ur_description), a note says that the shipped `ur5` model is written
//!   in `base`'s frame, so the same q gives postures turned by 180° about z.
//! * URDF has no gravity: the model gets (0, 0, −9.81) m/s² in the root
//!   frame ([`crate::spatial::DEFAULT_SPATIAL_GRAVITY`]).
//! * Names that are not identifiers are turned into identifiers (every
//!   other character becomes `_`), with a note.

use std::cell::OnceCell;
use std::collections::{HashMap, HashSet};
use std::ops::Range;

use roxmltree::{Document, Node};

use crate::IssueKind;
use crate::error::{ModelError, Problem};
use crate::ident::check_identifier;
use crate::lines::LineIndex;
use crate::spatial_issue::{
    ChainEnd, LimitProblem, LockRefusal, NameOf, ReadIssue, SpatialIssue, UrdfIssue,
};
use nalgebra::{Matrix3, Vector3};

use crate::spatial::{
    DEFAULT_SPATIAL_GRAVITY, Inertia, Joint, JointType, Limits, Origin, SpatialLink, SpatialModel,
    check_axis, merge_body, norm, unit_axis,
};
use crate::spatial_raw::unit_of;
use crate::spatial_toml::{Loaded, stem};
use crate::toml_front::line_col;

/// Which chain of the tree to import.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Selection {
    /// The fixed base link; default: the unique link that is no joint's
    /// child.
    pub root: Option<String>,
    /// The last link of the chain; default: the unique leaf below the root.
    pub tip: Option<String>,
    /// What becomes of the subtrees behind a movable joint off the chain.
    pub side_branches: SideBranches,
    /// Positions (rad or m) at which named joints off the chain are locked
    /// by [`SideBranches::Lock`] instead of 0; each must name a revolute,
    /// continuous or prismatic joint off the chain.
    pub locked_at: Vec<(String, f64)>,
}

/// What the importer does with a side branch behind a movable joint (a
/// finger joint): a subtree hanging off a link of the chain (the tip's
/// included) whose path from that link passes through a joint that is not
/// `fixed`. Subtrees attached through fixed joints only are always merged
/// into their chain link as rigid payload.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SideBranches {
    /// Lock every such joint at its zero position (the joint frame is its
    /// `<origin>`) and merge the links behind it into the chain link as
    /// rigid payload, as Pinocchio's `buildReducedModel` does with the
    /// neutral configuration; the import notes which joints were locked.
    #[default]
    Lock,
    /// Leave the links behind such joints out of the model (their mass is
    /// lost; the import notes how much).
    Drop,
}

impl SideBranches {
    /// The spelling in options: `"lock"` or `"drop"`.
    pub fn as_str(self) -> &'static str {
        match self {
            SideBranches::Lock => "lock",
            SideBranches::Drop => "drop",
        }
    }
}

impl std::str::FromStr for SideBranches {
    type Err = String;

    /// `lock` or `drop`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lock" => Ok(SideBranches::Lock),
            "drop" => Ok(SideBranches::Drop),
            _ => Err(format!(
                "side branches are `lock` (lock their joints at 0 and merge them) or `drop` (leave them out), not `{s}`"
            )),
        }
    }
}

impl std::fmt::Display for SideBranches {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The deepest element nesting a URDF file may have (real files nest a
/// handful of levels); deeper files are refused before parsing, as the XML
/// parser recurses once per level.
pub const MAX_XML_DEPTH: usize = 256;

/// The byte offset of the first start tag nested deeper than
/// [`MAX_XML_DEPTH`], if any. A lexical scan: comments, CDATA sections,
/// processing instructions and quoted attribute values are skipped; it stops
/// at a `<!DOCTYPE`, which the parser refuses anyway.
fn too_deep(source: &str) -> Option<usize> {
    let b = source.as_bytes();
    let find = |from: usize, pat: &[u8]| -> Option<usize> {
        b.get(from..)?
            .windows(pat.len())
            .position(|w| w == pat)
            .map(|i| from + i + pat.len())
    };
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(at) = b.get(i..)?.iter().position(|&c| c == b'<').map(|k| i + k) {
        let rest = &b[at..];
        if rest.starts_with(b"<!--") {
            i = find(at + 4, b"-->")?;
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(at + 9, b"]]>")?;
        } else if rest.starts_with(b"<?") {
            i = find(at + 2, b"?>")?;
        } else if rest.starts_with(b"<!") {
            return None;
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = at + 2;
        } else {
            let mut j = at + 1;
            let mut quote = None;
            while j < b.len() {
                let c = b[j];
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => break,
                    None => {}
                }
                j += 1;
            }
            if j >= b.len() {
                return None;
            }
            if b[j - 1] != b'/' {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Some(at);
                }
            }
            i = j + 1;
        }
    }
    None
}

/// At most [`SHOWN_NAMES`] names of a list, then how many more there are:
/// `` `a`, `b`, `c`, `d`, `e` and 7 more ``.
fn summary(list: &[&str]) -> String {
    let shown = names(&list[..list.len().min(SHOWN_NAMES)]);
    match list.len().saturating_sub(SHOWN_NAMES) {
        0 => shown,
        more => format!("{shown} and {more} more"),
    }
}

/// How many names a message lists before it counts the rest.
const SHOWN_NAMES: usize = 5;

/// What the side branches of the chain add to it, and what the notes say.
struct Sides<'a> {
    /// Per chain link (by URDF name), the rigid payload in its frame.
    payload: HashMap<&'a str, SpatialLink>,
}

/// Walks the subtrees hanging off the chain's links (`chain`: the chain's
/// joints), merging their bodies into rigid payload per chain link: fixed
/// joints as they are, movable ones locked at zero or dropped (`mode`). The
/// walk is iterative and visits every link once. Notes name the merged,
/// locked and dropped parts (summarised).
fn side_branches<'a>(
    ctx: &mut Ctx<'_>,
    joints: &[JointInfo<'a, '_>],
    children: &HashMap<&'a str, Vec<usize>>,
    links: &HashMap<&'a str, Node<'_, '_>>,
    chain: &[usize],
    mode: SideBranches,
    locked_at: &[(String, f64)],
) -> Sides<'a> {
    let on_chain: HashSet<usize> = chain.iter().copied().collect();
    let given: HashMap<&str, f64> = locked_at.iter().map(|(n, q)| (n.as_str(), *q)).collect();
    let mut used: HashSet<&str> = HashSet::new();
    let none: &[usize] = &[];
    let mut payload = HashMap::new();
    // (names, mass, first joint) of what the notes report.
    let mut fixed: (Vec<&str>, f64, Option<usize>) = (Vec::new(), 0.0, None);
    let mut locked_joints: Vec<&str> = Vec::new();
    let mut locked_first: Option<usize> = None;
    let mut locked: (Vec<&str>, f64, Option<usize>) = (Vec::new(), 0.0, None);
    let mut dropped_joints: Vec<&str> = Vec::new();
    let mut dropped: (Vec<&str>, f64, Option<usize>) = (Vec::new(), 0.0, None);
    for &c in chain {
        let at = joints[c].child;
        let mut acc = SpatialLink::massless(at);
        // (joint, rotation and position of its parent link in `at`'s frame,
        // whether a movable joint lies between `at` and it).
        let mut stack: Vec<(usize, Matrix3<f64>, Vector3<f64>, bool)> = children
            .get(at)
            .map_or(none, Vec::as_slice)
            .iter()
            .rev()
            .filter(|k| !on_chain.contains(k))
            .map(|&k| (k, Matrix3::identity(), Vector3::zeros(), false))
            .collect();
        while let Some((k, r, p, behind)) = stack.pop() {
            let j = &joints[k];
            let what = format!("joint `{}`", j.name);
            let movable = match j.node.attribute("type") {
                None => {
                    let kind = ReadIssue::Missing {
                        field: format!("{what}.type"),
                    };
                    ctx.err(j.node, what.clone(), format!("{what} has no `type`"), kind);
                    continue;
                }
                Some("fixed") => false,
                Some("revolute" | "continuous" | "prismatic" | "floating" | "planar") => true,
                Some(t) => {
                    let kind = ReadIssue::UnknownJointType {
                        field: format!("{what}.type"),
                        got: t.to_string(),
                    };
                    ctx.err_attr(
                        j.node,
                        "type",
                        format!("{what}.type"),
                        format!(
                            "{what}: unknown joint type \"{t}\" (expected revolute, continuous, prismatic, fixed, floating or planar)"
                        ),
                        kind,
                    );
                    continue;
                }
            };
            if movable && mode == SideBranches::Drop {
                dropped_joints.push(j.name);
                dropped.2.get_or_insert(k);
                // Everything behind it is left out.
                let mut below = vec![j.child];
                while let Some(l) = below.pop() {
                    if let Some(m) = stated_mass(links[l]) {
                        dropped.0.push(l);
                        dropped.1 += m;
                    }
                    below.extend(
                        children
                            .get(l)
                            .map_or(none, Vec::as_slice)
                            .iter()
                            .rev()
                            .map(|&k| joints[k].child),
                    );
                }
                continue;
            }
            let Some(o) = origin(ctx, j.node, &what) else {
                continue;
            };
            let (mut r, mut p) = (r * o.rotation(), p + r * Vector3::from(o.xyz));
            // A given position: the joint's motion about or along its axis.
            if let Some(&q) = given.get(j.name).filter(|_| movable) {
                used.insert(j.name);
                let axis = match child(j.node, "axis") {
                    Some(a) => match triple(ctx, a, "xyz", &format!("{what}.axis"), "") {
                        Some(v) => match check_axis(v) {
                            Ok(()) => Some(Vector3::from(unit_axis(v))),
                            Err(problem) => {
                                let kind = SpatialIssue::Axis {
                                    field: format!("{what}.axis"),
                                    problem,
                                };
                                ctx.err_attr(
                                    a,
                                    "xyz",
                                    format!("{what}.axis"),
                                    format!("{what}: the axis must be a nonzero direction"),
                                    kind,
                                );
                                None
                            }
                        },
                        None => None,
                    },
                    None => Some(Vector3::x()),
                };
                let Some(axis) = axis else { continue };
                match j.node.attribute("type") {
                    Some("revolute" | "continuous") => {
                        r *= nalgebra::Rotation3::from_axis_angle(
                            &nalgebra::Unit::new_unchecked(axis),
                            q,
                        )
                        .matrix();
                    }
                    Some("prismatic") => p += r * axis * q,
                    _ => {
                        let kind = UrdfIssue::NotLockable {
                            joint: j.name.to_string(),
                            why: LockRefusal::NotOneCoordinate,
                        };
                        ctx.err(
                            j.node,
                            what.clone(),
                            format!(
                                "{what}: only revolute, continuous and prismatic joints can be locked at a given position"
                            ),
                            kind,
                        );
                        continue;
                    }
                }
            }
            let behind = behind || movable;
            if movable {
                locked_joints.push(j.name);
                locked_first.get_or_insert(k);
            }
            if let Some(body) = inertial(ctx, links[j.child], j.child, true)
                && !body.is_massless()
            {
                acc = merge_body(&acc, &body, &r, &p);
                let list = if behind { &mut locked } else { &mut fixed };
                list.0.push(j.child);
                list.1 += body.mass;
                list.2.get_or_insert(k);
            }
            for &k in children
                .get(j.child)
                .map_or(none, Vec::as_slice)
                .iter()
                .rev()
            {
                stack.push((k, r, p, behind));
            }
        }
        if !acc.is_massless() {
            payload.insert(at, acc);
        }
    }
    for (name, q) in locked_at {
        let field = format!("joint `{name}` locked at");
        let bad = if !q.is_finite() {
            Some((
                format!("joint `{name}`: the lock position must be finite, got {q}"),
                IssueKind::NotFinite { field, value: *q },
            ))
        } else {
            crate::raw::check_magnitude(&field, "", *q)
                .err()
                .map(|kind| (kind.to_string(), kind))
        };
        if let (Some((message, kind)), Some(j)) = (bad, joints.first()) {
            ctx.err(
                j.node.document().root_element(),
                "locked_at".into(),
                message,
                kind,
            );
        }
        if !used.contains(name.as_str()) {
            let why = if mode == SideBranches::Drop {
                LockRefusal::Dropped
            } else {
                LockRefusal::NotInSideBranch
            };
            if let Some(j) = joints.first() {
                let root = j.node.document().root_element();
                let kind = UrdfIssue::NotLockable {
                    joint: name.clone(),
                    why,
                };
                ctx.err(root, "locked_at".into(), kind.to_string(), kind);
            }
        }
    }
    // Sums of masses, to 9 significant digits (no summation noise).
    let kg = |m: f64| {
        let rounded = format!("{m:.8e}").parse::<f64>().unwrap_or(m);
        format!("{} kg", crate::human(rounded))
    };
    if let (Some(k), n) = (fixed.2, fixed.0.len()) {
        ctx.note(
            joints[k].node,
            "side branches".into(),
            format!(
                "link{} {} ({}) hang{} off the chain through fixed joints: merged into the chain as rigid payload",
                if n == 1 { "" } else { "s" },
                summary(&fixed.0),
                kg(fixed.1),
                if n == 1 { "s" } else { "" },
            ),
        );
    }
    if let Some(k) = locked_first {
        let behind = if locked.0.is_empty() {
            "with no mass behind".to_string()
        } else {
            format!(
                "link{} {} ({}) merged into the chain as rigid payload",
                if locked.0.len() == 1 { "" } else { "s" },
                summary(&locked.0),
                kg(locked.1)
            )
        };
        ctx.note(
            joints[k].node,
            "side branches".into(),
            format!(
                "joint{} {} off the chain {} locked at q = 0{}, {behind} (`--side-branches drop` leaves them out)",
                if locked_joints.len() == 1 { "" } else { "s" },
                summary(&locked_joints),
                if locked_joints.len() == 1 { "is" } else { "are" },
                if used.is_empty() { "" } else { " or the position given" },
            ),
        );
    }
    if let Some(k) = dropped.2 {
        let mass = if dropped.0.is_empty() {
            "no mass is lost".to_string()
        } else {
            format!(
                "the mass of link{} {} ({}) is left out",
                if dropped.0.len() == 1 { "" } else { "s" },
                summary(&dropped.0),
                kg(dropped.1)
            )
        };
        ctx.note(
            joints[k].node,
            "side branches".into(),
            format!(
                "joint{} {} off the chain and what hangs behind {} {} not imported (`--side-branches drop`): {mass}",
                if dropped_joints.len() == 1 { "" } else { "s" },
                summary(&dropped_joints),
                if dropped_joints.len() == 1 { "it" } else { "them" },
                if dropped_joints.len() == 1 { "is" } else { "are" },
            ),
        );
    }
    Sides { payload }
}

/// The positive mass a link's `<inertial>` states, read leniently (for
/// links left out, whose values are not checked).
fn stated_mass(link: Node<'_, '_>) -> Option<f64> {
    child(link, "inertial")
        .and_then(|i| child(i, "mass"))
        .and_then(|m| m.attribute("value"))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|m| *m > 0.0 && m.is_finite())
}

struct Ctx<'s> {
    source: &'s str,
    /// Line starts, indexed on the first problem or note: each costs a
    /// binary search, not a scan from the start (linear in the file for
    /// any number of messages).
    lines: OnceCell<LineIndex<'s>>,
    problems: Vec<Problem>,
    notes: Vec<Problem>,
}

impl Ctx<'_> {
    /// 1-based line and column of a byte offset.
    fn line_col(&self, offset: usize) -> (usize, usize) {
        self.lines
            .get_or_init(|| LineIndex::new(self.source))
            .line_col(offset)
    }

    fn at(
        &self,
        range: Range<usize>,
        field: String,
        message: String,
        kind: Option<IssueKind>,
    ) -> Problem {
        let (line, column) = self.line_col(range.start);
        Problem {
            line,
            column,
            field,
            message,
            kind,
        }
    }

    /// A problem at `node`: `message` in the URDF reader's wording, `kind` what it is.
    fn err(
        &mut self,
        node: Node<'_, '_>,
        field: String,
        message: String,
        kind: impl Into<IssueKind>,
    ) {
        let p = self.at(node.range(), field, message, Some(kind.into()));
        self.problems.push(p);
    }

    /// A problem at `node`'s attribute `attr` (at `node` when it has none).
    fn err_attr(
        &mut self,
        node: Node<'_, '_>,
        attr: &str,
        field: String,
        message: String,
        kind: impl Into<IssueKind>,
    ) {
        let range = node
            .attribute_node(attr)
            .map_or_else(|| node.range(), |a| a.range());
        let p = self.at(range, field, message, Some(kind.into()));
        self.problems.push(p);
    }

    fn note(&mut self, node: Node<'_, '_>, field: String, message: String) {
        let p = self.at(node.range(), field, message, None);
        self.notes.push(p);
    }
}

fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children()
        .find(|c| c.is_element() && c.has_tag_name(tag))
}

/// Parses a number attribute; `what` names the element for messages.
fn number(ctx: &mut Ctx<'_>, node: Node<'_, '_>, attr: &str, what: &str) -> Option<f64> {
    let text = node.attribute(attr)?;
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => {
            // `<mass value>` is the link's mass.
            let (field, key) = if attr == "value" {
                (what.to_string(), what)
            } else {
                (format!("{what}.{attr}"), attr)
            };
            match crate::raw::check_magnitude(&field, unit_of(key), x) {
                Ok(()) => Some(x),
                Err(kind) => {
                    ctx.err_attr(node, attr, field, kind.to_string(), kind);
                    None
                }
            }
        }
        _ => {
            let kind = ReadIssue::NotANumber {
                field: format!("{what}.{attr}"),
                text: text.to_string(),
            };
            ctx.err_attr(
                node,
                attr,
                format!("{what}.{attr}"),
                format!("{what}: {attr}=\"{text}\" is not a finite number"),
                kind,
            );
            None
        }
    }
}

/// Parses a required number attribute.
fn required(ctx: &mut Ctx<'_>, node: Node<'_, '_>, attr: &str, what: &str) -> Option<f64> {
    if node.attribute(attr).is_none() {
        let kind = ReadIssue::Missing {
            field: format!("{what}.{attr}"),
        };
        ctx.err(
            node,
            format!("{what}.{attr}"),
            format!(
                "{what}: <{}> has no `{attr}` attribute",
                node.tag_name().name()
            ),
            kind,
        );
        return None;
    }
    number(ctx, node, attr, what)
}

/// Parses a three-number attribute such as `xyz="0 0 0.1"`, in `unit`.
fn triple(
    ctx: &mut Ctx<'_>,
    node: Node<'_, '_>,
    attr: &str,
    what: &str,
    unit: &'static str,
) -> Option<[f64; 3]> {
    let text = node.attribute(attr)?;
    let parts: Vec<Option<f64>> = text
        .split_whitespace()
        .map(|s| s.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    match parts.as_slice() {
        [Some(a), Some(b), Some(c)] => {
            let field = format!("{what}.{attr}");
            let bad = [*a, *b, *c]
                .iter()
                .find_map(|&x| crate::raw::check_magnitude(&field, unit, x).err());
            match bad {
                None => Some([*a, *b, *c]),
                Some(kind) => {
                    ctx.err_attr(node, attr, field, kind.to_string(), kind);
                    None
                }
            }
        }
        _ => {
            let kind = ReadIssue::NotANumber {
                field: format!("{what}.{attr}"),
                text: text.to_string(),
            };
            ctx.err_attr(
                node,
                attr,
                format!("{what}.{attr}"),
                format!("{what}: {attr}=\"{text}\" must be three finite numbers"),
                kind,
            );
            None
        }
    }
}

/// `<origin xyz rpy>` under `node`, identity when absent.
fn origin(ctx: &mut Ctx<'_>, node: Node<'_, '_>, what: &str) -> Option<Origin> {
    let Some(o) = child(node, "origin") else {
        return Some(Origin::IDENTITY);
    };
    let what = format!("{what}.origin");
    let xyz = match o.attribute("xyz") {
        Some(_) => triple(ctx, o, "xyz", &what, "m"),
        None => Some([0.0; 3]),
    };
    let rpy = match o.attribute("rpy") {
        Some(_) => triple(ctx, o, "rpy", &what, "rad"),
        None => Some([0.0; 3]),
    };
    Some(Origin {
        xyz: xyz?,
        rpy: rpy?,
    })
}

/// The inertials of a link in its own frame; `None` after an error.
/// `quiet` leaves out the notes on massless frames (for side branches, which
/// are summarised instead).
fn inertial(ctx: &mut Ctx<'_>, link: Node<'_, '_>, name: &str, quiet: bool) -> Option<SpatialLink> {
    let what = format!("link `{}`", link.attribute("name").unwrap_or(""));
    let Some(inertial) = child(link, "inertial") else {
        if !quiet {
            ctx.note(
                link,
                what.clone(),
                format!("{what} has no <inertial>; treated as a massless frame"),
            );
        }
        return Some(SpatialLink::massless(name));
    };
    let frame = origin(ctx, inertial, &format!("{what}.inertial"));
    let mass = match child(inertial, "mass") {
        None => {
            let kind = ReadIssue::Missing {
                field: format!("{what}.inertial.mass"),
            };
            ctx.err(
                inertial,
                format!("{what}.inertial.mass"),
                format!("{what}: <inertial> has no <mass>"),
                kind,
            );
            None
        }
        Some(m) => match required(ctx, m, "value", &format!("{what}.mass")) {
            // Zero is decided below, with the tensor.
            Some(v) if v >= 0.0 => Some(v),
            Some(v) => {
                let kind = IssueKind::NotPositive {
                    field: format!("{what}.mass"),
                    unit: "kg",
                    value: v,
                };
                ctx.err_attr(
                    m,
                    "value",
                    format!("{what}.mass"),
                    format!(
                        "{what}: mass must be > 0 kg, got {v} (remove the <inertial> of a massless frame)"
                    ),
                    kind,
                );
                None
            }
            None => None,
        },
    };
    let tensor = match child(inertial, "inertia") {
        None => {
            let kind = ReadIssue::Missing {
                field: format!("{what}.inertial.inertia"),
            };
            ctx.err(
                inertial,
                format!("{what}.inertial.inertia"),
                format!("{what}: <inertial> has no <inertia>"),
                kind,
            );
            None
        }
        Some(i) => {
            let w = format!("{what}.inertia");
            let mut v: Vec<Option<f64>> = Vec::with_capacity(6);
            for a in ["ixx", "iyy", "izz"] {
                v.push(required(ctx, i, a, &w));
            }
            for a in ["ixy", "ixz", "iyz"] {
                v.push(match i.attribute(a) {
                    Some(_) => number(ctx, i, a, &w),
                    None => Some(0.0),
                });
            }
            match v.as_slice() {
                [
                    Some(ixx),
                    Some(iyy),
                    Some(izz),
                    Some(ixy),
                    Some(ixz),
                    Some(iyz),
                ] => {
                    let tensor = Inertia {
                        ixx: *ixx,
                        iyy: *iyy,
                        izz: *izz,
                        ixy: *ixy,
                        ixz: *ixz,
                        iyz: *iyz,
                    };
                    match tensor.check() {
                        Ok(()) => Some(tensor),
                        Err(why) => {
                            let kind = SpatialIssue::Inertia {
                                field: w.clone(),
                                problem: why,
                            };
                            ctx.err(i, w.clone(), format!("{what}: the inertia {why}"), kind);
                            None
                        }
                    }
                }
                _ => None,
            }
        }
    };
    let (frame, mass, tensor) = (frame?, mass?, tensor?);
    if mass == 0.0 {
        // Real files mark frames with an all-zero inertial; a zero mass that
        // still has a tensor is a mistake.
        let m = child(inertial, "mass").unwrap_or(inertial);
        if tensor == Inertia::ZERO {
            if !quiet {
                ctx.note(
                    m,
                    what.clone(),
                    format!("{what} has mass 0 and a zero inertia; treated as a massless frame"),
                );
            }
            return Some(SpatialLink::massless(name));
        }
        let kind = SpatialIssue::MasslessWithInertia {
            field: what.clone(),
        };
        ctx.err_attr(
            m,
            "value",
            format!("{what}.mass"),
            format!(
                "{what}: mass must be > 0 kg, got 0 with a nonzero inertia (remove the <inertial> of a massless frame)"
            ),
            kind,
        );
        return None;
    }
    Some(SpatialLink {
        name: name.to_string(),
        mass,
        com: frame.xyz,
        inertia: tensor.rotated(&frame.rotation()),
    })
}

/// Turns a URDF name into an identifier that is not in `taken`.
fn identifier(name: &str, taken: &mut HashSet<String>) -> String {
    let mut id: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    if check_identifier(&id).is_err() {
        id.push('_');
    }
    let mut unique = id.clone();
    let mut k = 2;
    while taken.contains(&unique) {
        unique = format!("{id}_{k}");
        k += 1;
    }
    taken.insert(unique.clone());
    unique
}

struct JointInfo<'a, 'i> {
    node: Node<'a, 'i>,
    name: &'a str,
    parent: &'a str,
    child: &'a str,
}

/// Imports the chain `selection` picks from URDF source. `origin` names the
/// source in messages; the model is named after the robot.
///
/// ```
/// use armdyn_model::urdf::{Selection, import};
///
/// let urdf = r#"<robot name="pendulum">
///   <link name="base"/>
///   <link name="bob">
///     <inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
///       <inertia ixx="0" iyy="0" izz="0"/></inertial>
///   </link>
///   <joint name="pivot" type="continuous">
///     <parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>
///   </joint>
/// </robot>"#;
/// let model = import(urdf, "pendulum.urdf", &Selection::default()).unwrap().model;
/// assert_eq!(model.dof(), 1);
/// assert_eq!(model.gravity, [0.0, 0.0, -9.81]);
/// assert_eq!(model.joints[0].link.com, [0.0, 0.0, -0.5]);
///
/// let err = import(&urdf.replace("continuous", "floating"), "p.urdf", &Selection::default());
/// assert_eq!(
///     err.unwrap_err().to_string(),
///     "p.urdf:7:23: joint `pivot`: floating joints are not supported (a serial chain has one coordinate per joint)"
/// );
/// ```
pub fn import(
    source: &str,
    origin_name: &str,
    selection: &Selection,
) -> Result<Loaded<SpatialModel>, ModelError> {
    let fail = |problems: Vec<Problem>| ModelError {
        origin: origin_name.to_string(),
        problems,
    };
    if let Some(at) = too_deep(source) {
        let (line, column) = line_col(source, at);
        return Err(fail(vec![Problem {
            line,
            column,
            field: String::new(),
            message: format!(
                "XML elements nest deeper than {MAX_XML_DEPTH} levels here (a URDF file needs a few); refused"
            ),
            kind: Some(UrdfIssue::TooDeep(MAX_XML_DEPTH).into()),
        }]));
    }
    let doc = match Document::parse(source) {
        Ok(doc) => doc,
        Err(e) => {
            let pos = e.pos();
            return Err(fail(vec![Problem {
                line: pos.row as usize,
                column: pos.col as usize,
                field: String::new(),
                message: format!("XML syntax error: {e}"),
                kind: None,
            }]));
        }
    };
    let mut ctx = Ctx {
        source,
        lines: OnceCell::new(),
        problems: Vec::new(),
        notes: Vec::new(),
    };
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        let kind = UrdfIssue::NotRobot(robot.tag_name().name().to_string());
        ctx.err(robot, String::new(), kind.to_string(), kind);
        return Err(fail(ctx.problems));
    }

    // Links and joints by name.
    let mut links: HashMap<&str, Node<'_, '_>> = HashMap::new();
    let mut link_order: Vec<&str> = Vec::new();
    let mut joints: Vec<JointInfo<'_, '_>> = Vec::new();
    let mut joint_names: HashSet<&str> = HashSet::new();
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => match node.attribute("name") {
                None => {
                    let kind = UrdfIssue::Unnamed { of: NameOf::Link };
                    ctx.err(node, "link".into(), kind.to_string(), kind);
                }
                Some(n) => {
                    if links.insert(n, node).is_some() {
                        let kind = UrdfIssue::DefinedTwice {
                            of: NameOf::Link,
                            name: n.to_string(),
                        };
                        ctx.err(node, format!("link `{n}`"), kind.to_string(), kind);
                    } else {
                        link_order.push(n);
                    }
                }
            },
            "joint" => {
                let Some(name) = node.attribute("name") else {
                    let kind = UrdfIssue::Unnamed { of: NameOf::Joint };
                    ctx.err(node, "joint".into(), kind.to_string(), kind);
                    continue;
                };
                let parent = child(node, "parent").and_then(|c| c.attribute("link"));
                let ch = child(node, "child").and_then(|c| c.attribute("link"));
                for (tag, found) in [("parent", parent), ("child", ch)] {
                    if found.is_none() {
                        let kind = ReadIssue::Missing {
                            field: format!("joint `{name}`.{tag}"),
                        };
                        ctx.err(
                            node,
                            format!("joint `{name}`.{tag}"),
                            format!("joint `{name}` has no <{tag} link=\"…\"/>"),
                            kind,
                        );
                    }
                }
                if let (Some(parent), Some(child)) = (parent, ch) {
                    if !joint_names.insert(name) {
                        let kind = UrdfIssue::DefinedTwice {
                            of: NameOf::Joint,
                            name: name.to_string(),
                        };
                        ctx.err(node, format!("joint `{name}`"), kind.to_string(), kind);
                    }
                    joints.push(JointInfo {
                        node,
                        name,
                        parent,
                        child,
                    });
                }
            }
            _ => {}
        }
    }
    for j in &joints {
        for (tag, l) in [("parent", j.parent), ("child", j.child)] {
            if !links.contains_key(l) {
                let node = child(j.node, tag).unwrap_or(j.node);
                let kind = UrdfIssue::UnknownLink {
                    joint: j.name.to_string(),
                    tag,
                    link: l.to_string(),
                };
                ctx.err(
                    node,
                    format!("joint `{}`.{tag}", j.name),
                    kind.to_string(),
                    kind,
                );
            }
        }
    }
    // Each link has at most one parent joint.
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    for (k, j) in joints.iter().enumerate() {
        if let Some(&first) = parent_joint.get(j.child) {
            let first = &joints[first];
            let line = ctx.line_col(first.node.range().start).0;
            let kind = UrdfIssue::TwoParents {
                link: j.child.to_string(),
                first: first.name.to_string(),
                second: j.name.to_string(),
            };
            ctx.err(
                j.node,
                format!("joint `{}`", j.name),
                format!(
                    "link `{}` has two parents: joint `{}` (line {line}) and joint `{}`; closed loops are not supported",
                    j.child, first.name, j.name
                ),
                kind,
            );
        } else {
            parent_joint.insert(j.child, k);
        }
    }
    if !ctx.problems.is_empty() {
        return Err(fail(ctx.problems));
    }
    if links.is_empty() {
        let kind = UrdfIssue::NoLinks;
        ctx.err(robot, "robot".into(), kind.to_string(), kind);
        return Err(fail(ctx.problems));
    }

    // Every link hangs below a link that is no joint's child, unless the
    // joints close a loop.
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in joints.iter().enumerate() {
        children.entry(j.parent).or_default().push(k);
    }
    let mut reached: HashSet<&str> = link_order
        .iter()
        .copied()
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    let mut stack: Vec<&str> = reached.iter().copied().collect();
    while let Some(l) = stack.pop() {
        for &k in children.get(l).map(Vec::as_slice).unwrap_or(&[]) {
            if reached.insert(joints[k].child) {
                stack.push(joints[k].child);
            }
        }
    }
    if let Some(j) = joints.iter().find(|j| !reached.contains(j.child)) {
        let mut in_loop: Vec<&str> = joints
            .iter()
            .filter(|j| !reached.contains(j.child))
            .map(|j| j.name)
            .collect();
        in_loop.sort_unstable();
        let message = format!(
            "joints {} form a closed loop, which a serial chain cannot have",
            summary(&in_loop)
        );
        let kind = UrdfIssue::Loop {
            joints: in_loop.iter().map(|j| j.to_string()).collect(),
        };
        ctx.err(j.node, format!("joint `{}`", j.name), message, kind);
        return Err(fail(ctx.problems));
    }

    // Root.
    let root: &str = match &selection.root {
        Some(r) => match links.get_key_value(r.as_str()) {
            Some((k, _)) => k,
            None => {
                let kind = UrdfIssue::NoSuchLink {
                    end: ChainEnd::Root,
                    link: r.clone(),
                };
                ctx.err(
                    robot,
                    "root".into(),
                    format!(
                        "root link `{r}` does not exist (links: {})",
                        summary(&link_order)
                    ),
                    kind,
                );
                return Err(fail(ctx.problems));
            }
        },
        None => {
            let roots: Vec<&str> = link_order
                .iter()
                .copied()
                .filter(|l| !parent_joint.contains_key(l))
                .collect();
            match roots.as_slice() {
                [r] => r,
                [] => {
                    let kind = UrdfIssue::NoRoot;
                    ctx.err(robot, "root".into(), kind.to_string(), kind);
                    return Err(fail(ctx.problems));
                }
                many => {
                    let kind = UrdfIssue::SeveralRoots {
                        links: many.iter().map(|l| l.to_string()).collect(),
                    };
                    ctx.err(
                        robot,
                        "root".into(),
                        format!(
                            "several links are no joint's child ({}); choose the base with the root selection",
                            summary(many)
                        ),
                        kind,
                    );
                    return Err(fail(ctx.problems));
                }
            }
        }
    };
    // The links below the root.
    let mut below = vec![root];
    let mut seen: HashSet<&str> = HashSet::from([root]);
    let mut i = 0;
    while i < below.len() {
        for &k in children.get(below[i]).map(Vec::as_slice).unwrap_or(&[]) {
            let c = joints[k].child;
            if seen.insert(c) {
                below.push(c);
            } else {
                let kind = UrdfIssue::Loop {
                    joints: vec![joints[k].name.to_string()],
                };
                ctx.err(
                    joints[k].node,
                    format!("joint `{}`", joints[k].name),
                    format!(
                        "joint `{}` leads back to link `{c}`: closed loops are not supported",
                        joints[k].name
                    ),
                    kind,
                );
                return Err(fail(ctx.problems));
            }
        }
        i += 1;
    }
    let tip: &str = match &selection.tip {
        Some(t) => {
            let Some((k, _)) = links.get_key_value(t.as_str()) else {
                let kind = UrdfIssue::NoSuchLink {
                    end: ChainEnd::Tip,
                    link: t.clone(),
                };
                ctx.err(
                    robot,
                    "tip".into(),
                    format!(
                        "tip link `{t}` does not exist (links: {})",
                        summary(&link_order)
                    ),
                    kind,
                );
                return Err(fail(ctx.problems));
            };
            if !seen.contains(k) {
                let kind = UrdfIssue::TipNotBelowRoot {
                    tip: t.clone(),
                    root: root.to_string(),
                };
                ctx.err(links[k], "tip".into(), kind.to_string(), kind);
                return Err(fail(ctx.problems));
            }
            k
        }
        None => {
            let leaves: Vec<&str> = below
                .iter()
                .copied()
                .filter(|l| !children.contains_key(l))
                .collect();
            match leaves.as_slice() {
                [t] => t,
                many => {
                    let branch = below
                        .iter()
                        .find(|l| children.get(*l).is_some_and(|c| c.len() > 1))
                        .copied()
                        .unwrap_or(root);
                    let kind = UrdfIssue::Branches {
                        link: branch.to_string(),
                        leaves: many.iter().map(|l| l.to_string()).collect(),
                    };
                    ctx.err(
                        links[branch],
                        "tip".into(),
                        format!(
                            "the tree branches at link `{branch}`; choose the chain's end with the tip selection (leaves: {})",
                            summary(many)
                        ),
                        kind,
                    );
                    return Err(fail(ctx.problems));
                }
            }
        }
    };

    // The joints from the root to the tip.
    let mut chain: Vec<usize> = Vec::new();
    let mut at = tip;
    while at != root {
        let k = parent_joint[at];
        chain.push(k);
        at = joints[k].parent;
    }
    chain.reverse();

    // The UR convention: ur_description's `base` frame is `base_link` turned
    // by π about z, and the shipped `ur5` model is written in `base`.
    if let Some(j) = children
        .get(root)
        .map_or(&[][..], Vec::as_slice)
        .iter()
        .map(|&k| &joints[k])
        .find(|j| j.child == "base" && j.node.attribute("type") == Some("fixed"))
    {
        let rpy: Vec<Option<u8>> = child(j.node, "origin")
            .and_then(|o| o.attribute("rpy"))
            .unwrap_or("0 0 0")
            .split_whitespace()
            .map(|a| a.parse::<f64>().ok().and_then(crate::spatial::quarter_turn))
            .collect();
        if rpy == [Some(0), Some(0), Some(2)] {
            ctx.note(
                j.node,
                "root".into(),
                format!(
                    "link `base` is the root `{root}` turned by 180° about z (the Universal Robots convention); \
                     the shipped `ur5` model is written in `base`'s frame, so the same q gives it postures \
                     turned by 180° about z against this chain's"
                ),
            );
        }
    }

    // Side branches: rigid payload of the chain's links.
    let payload = side_branches(
        &mut ctx,
        &joints,
        &children,
        &links,
        &chain,
        selection.side_branches,
        &selection.locked_at,
    )
    .payload;

    // Names as identifiers.
    let mut taken = HashSet::new();
    let mut rename = |ctx: &mut Ctx<'_>, node: Node<'_, '_>, kind: &str, name: &str| {
        let id = identifier(name, &mut taken);
        if id != name {
            ctx.note(
                node,
                format!("{kind} `{name}`"),
                format!("{kind} `{name}` is called `{id}` in the model (names are identifiers)"),
            );
        }
        id
    };
    let base = rename(&mut ctx, links[root], "link", root);
    if child(links[root], "inertial").is_some() {
        ctx.note(
            links[root],
            format!("link `{root}`"),
            format!("link `{root}` is the fixed base: its <inertial> does not enter the dynamics"),
        );
    }
    let mut model_joints = Vec::new();
    for &k in &chain {
        let j = &joints[k];
        let what = format!("joint `{}`", j.name);
        let node = j.node;
        let kind = match node.attribute("type") {
            None => {
                let kind = ReadIssue::Missing {
                    field: format!("{what}.type"),
                };
                ctx.err(node, what.clone(), format!("{what} has no `type`"), kind);
                None
            }
            Some(t) => match JointType::parse(t) {
                Some(k) => Some(k),
                None => {
                    let field = format!("{what}.type");
                    let (why, kind) = match t {
                        "floating" | "planar" => (
                            format!(
                                "{what}: {t} joints are not supported (a serial chain has one coordinate per joint)"
                            ),
                            ReadIssue::UnsupportedJointType {
                                field: field.clone(),
                                got: t.to_string(),
                            },
                        ),
                        _ => (
                            format!(
                                "{what}: unknown joint type \"{t}\" (expected revolute, continuous, prismatic or fixed)"
                            ),
                            ReadIssue::UnknownJointType {
                                field: field.clone(),
                                got: t.to_string(),
                            },
                        ),
                    };
                    ctx.err_attr(node, "type", field, why, kind);
                    None
                }
            },
        };
        if let Some(m) = child(node, "mimic") {
            let kind = UrdfIssue::Mimic {
                joint: j.name.to_string(),
            };
            ctx.err(
                m,
                format!("{what}.mimic"),
                format!("{what}: mimic joints are not supported (every joint of the chain has its own coordinate)"),
                kind,
            );
        }
        let joint_origin = origin(&mut ctx, node, &what);
        let axis = match (kind, child(node, "axis")) {
            (Some(k), Some(a)) if k.is_movable() => {
                match triple(&mut ctx, a, "xyz", &format!("{what}.axis"), "") {
                    Some(v) => match check_axis(v) {
                        Ok(()) => {
                            let n = norm(v);
                            if (n - 1.0).abs() > 1e-12 {
                                ctx.note(
                                    a,
                                    format!("{what}.axis"),
                                    format!("{what}: axis {v:?} has length {n}; normalised"),
                                );
                            }
                            Some(unit_axis(v))
                        }
                        Err(why) => {
                            let kind = SpatialIssue::Axis {
                                field: format!("{what}.axis"),
                                problem: why,
                            };
                            ctx.err_attr(
                                a,
                                "xyz",
                                format!("{what}.axis"),
                                format!("{what}: the axis {why}"),
                                kind,
                            );
                            None
                        }
                    },
                    None if a.attribute("xyz").is_none() => Some([1.0, 0.0, 0.0]),
                    None => None,
                }
            }
            _ => Some([1.0, 0.0, 0.0]),
        };
        let mut limits = Limits::default();
        if let (Some(k), Some(l)) = (kind, child(node, "limit"))
            && k.is_movable()
        {
            let w = format!("{what}.limit");
            if k != JointType::Continuous {
                limits.lower = Some(number(&mut ctx, l, "lower", &w).unwrap_or(0.0));
                limits.upper = Some(number(&mut ctx, l, "upper", &w).unwrap_or(0.0));
                if let (Some(lo), Some(hi)) = (limits.lower, limits.upper)
                    && lo > hi
                {
                    let kind = SpatialIssue::Limit {
                        field: format!("{w}.upper"),
                        problem: LimitProblem::BelowLower {
                            upper: hi,
                            lower: lo,
                        },
                    };
                    ctx.err(
                        l,
                        w.clone(),
                        format!("{what}: the upper limit {hi} lies below the lower limit {lo}"),
                        kind,
                    );
                }
            }
            for (attr, slot) in [
                ("velocity", &mut limits.velocity),
                ("effort", &mut limits.effort),
            ] {
                *slot = number(&mut ctx, l, attr, &w);
                if let Some(v) = *slot
                    && v < 0.0
                {
                    let unit = match (attr, k) {
                        ("velocity", JointType::Prismatic) => "m/s",
                        ("velocity", _) => "rad/s",
                        (_, JointType::Prismatic) => "N",
                        _ => "N·m",
                    };
                    let kind = SpatialIssue::Limit {
                        field: format!("{w}.{attr}"),
                        problem: LimitProblem::Negative { value: v, unit },
                    };
                    ctx.err_attr(
                        l,
                        attr,
                        format!("{w}.{attr}"),
                        format!("{what}: the {attr} limit must be >= 0, got {v}"),
                        kind,
                    );
                }
            }
        }
        let mut damping = 0.0;
        if let (Some(k), Some(d)) = (kind, child(node, "dynamics"))
            && k.is_movable()
        {
            let w = format!("{what}.dynamics");
            damping = number(&mut ctx, d, "damping", &w).unwrap_or(0.0);
            if damping < 0.0 {
                let kind = IssueKind::Negative {
                    field: format!("{w}.damping"),
                    unit: if k == JointType::Prismatic {
                        "N·s/m"
                    } else {
                        "N·m·s/rad"
                    },
                    value: damping,
                };
                ctx.err_attr(
                    d,
                    "damping",
                    format!("{w}.damping"),
                    format!("{what}: damping must be >= 0, got {damping}"),
                    kind,
                );
            }
            if number(&mut ctx, d, "friction", &w).is_some_and(|f| f != 0.0) {
                ctx.note(
                    d,
                    format!("{w}.friction"),
                    format!("{what}: Coulomb friction is not modelled and is ignored"),
                );
            }
        }
        let joint_name = rename(&mut ctx, node, "joint", j.name);
        let link_name = rename(&mut ctx, links[j.child], "link", j.child);
        let link = inertial(&mut ctx, links[j.child], &link_name, false).map(|own| {
            // The rigid payload of its side branches, in its frame.
            match payload.get(j.child) {
                Some(extra) => merge_body(&own, extra, &Matrix3::identity(), &Vector3::zeros()),
                None => own,
            }
        });
        if let (Some(kind), Some(origin), Some(axis), Some(link)) = (kind, joint_origin, axis, link)
        {
            model_joints.push(Joint {
                name: joint_name,
                kind,
                origin,
                axis,
                damping,
                limits,
                link,
            });
        }
    }
    if !ctx.problems.is_empty() {
        return Err(fail(ctx.problems));
    }
    let name = robot
        .attribute("name")
        .map(str::to_string)
        .unwrap_or_else(|| stem(origin_name));
    let model_name = identifier(&name, &mut HashSet::new());
    if model_name != name {
        ctx.note(
            robot,
            "robot".into(),
            format!("robot `{name}` is called `{model_name}` in the model (names are identifiers)"),
        );
    }
    let full = SpatialModel {
        name: model_name,
        gravity: DEFAULT_SPATIAL_GRAVITY,
        base,
        joints: model_joints,
        tip: Origin::IDENTITY,
    };
    let problems = crate::spatial::assembly_problems(&full);
    if !problems.is_empty() {
        for (i, message) in problems {
            let j = &joints[chain[i]];
            let node = if message.is_link() {
                links[j.child]
            } else {
                j.node
            };
            ctx.err(
                node,
                format!("joint `{}`", j.name),
                message.to_string(),
                SpatialIssue::Assembly(message),
            );
        }
        return Err(fail(ctx.problems));
    }
    let model = full.merge_fixed();
    if model.dof() == 0 {
        ctx.err(
            links[tip],
            "tip".into(),
            format!("the chain from link `{root}` to link `{tip}` has no movable joint"),
            SpatialIssue::NoMovableJoint,
        );
        return Err(fail(ctx.problems));
    }
    if let Some(k) = crate::spatial::first_idle_joint(&model) {
        // Movable joints keep their order through the merge.
        let node = chain
            .iter()
            .map(|&c| joints[c].node)
            .filter(|n| n.attribute("type") != Some("fixed"))
            .nth(k)
            .unwrap_or(robot);
        let name = node.attribute("name").unwrap_or("");
        ctx.err(
            node,
            format!("joint `{name}`"),
            format!(
                "joint `{name}` moves no mass: every link from it to the tip is massless, so the mass matrix is singular"
            ),
            SpatialIssue::IdleJoint {
                joint: name.to_string(),
            },
        );
        return Err(fail(ctx.problems));
    }
    let mut notes = ctx.notes;
    notes.sort_by_key(|n| (n.line, n.column));
    Ok(Loaded { model, notes })
}

fn names(list: &[&str]) -> String {
    list.iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads a URDF file (see [`import`]).
pub fn import_file(
    path: &std::path::Path,
    selection: &Selection,
) -> Result<Loaded<SpatialModel>, ModelError> {
    let source = crate::spatial_toml::read(path)?;
    import(&source, &path.display().to_string(), selection)
}

/// The model file `armdyn import` writes: a header naming the source, the
/// chain and the assumed gravity, the notes as comments, then
/// [`SpatialModel::to_toml_string`].
pub fn to_toml(loaded: &Loaded<SpatialModel>, source_name: &str) -> String {
    let m = &loaded.model;
    let tip = m
        .joints
        .last()
        .map_or(m.base.as_str(), |j| j.link.name.as_str());
    let mut out = format!(
        "# Imported from {source_name}: the chain from `{}` to `{tip}` (the last moving link), fixed joints merged.\n# URDF has no gravity: (0, 0, -9.81) m/s² along -z of the base is assumed.\n",
        m.base
    );
    for n in &loaded.notes {
        out.push_str(&format!("# note: {n}\n"));
    }
    out.push_str(&m.to_toml_string());
    out
}
