//! Anthropometric arm models: link parameters scaled from a subject's body
//! height `H` (m) and body mass `M` (kg) with Winter's segment table.
//!
//! A segment `s` with table fractions `(μ_s, λ_s, c_s, ρ_s)` (see
//! [`SegmentData`]) becomes a [`Link`] with
//!
//! * mass `m = μ_s·M`,
//! * length `l = λ_s·H`,
//! * centre of mass `r = c_s·l` from the proximal joint,
//! * inertia about the centre of mass `I = m·(ρ_s·l)²`,
//! * damping 0.
//!
//! [`arm`] chains segments into a [`Model`] with relative angles and gravity
//! [`DEFAULT_GRAVITY`]; [`arm_toml`] and [`write_arm_file`] write it as a
//! model file whose header comment cites the table, the subject and the
//! segments.
//!
//! ```
//! use armdyn_model::anthropometric::{Segment, Subject, arm};
//!
//! let subject = Subject::new(1.80, 75.0).unwrap();
//! let model = arm(subject, &[Segment::UpperArm, Segment::ForearmAndHand]).unwrap();
//! assert!((model.links[0].mass - 2.1).abs() < 1e-12); // 0.028 · 75 kg
//! assert!((model.links[1].mass - 1.65).abs() < 1e-12); // 0.022 · 75 kg
//! assert!((model.links[0].length - 0.3348).abs() < 1e-12); // 0.186 · 1.80 m
//! ```
//!
//! # Source
//!
//! Mass, centre-of-mass and radius-of-gyration fractions are those of
//! D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.
//! (Wiley, 2009), Table 4.1 ("Anthropometric Data"); segment lengths are the
//! fractions of body height of Fig. 4.1 (after Drillis & Contini). See
//! [`WINTER_2009`] and [`WINTER_TABLE_4_1`].
//!
//! Winter defines each segment by its end points, and every fraction of a
//! row is relative to that row's length. In particular the *forearm and
//! hand* row runs from the elbow axis to the ulnar styloid (the wrist): its
//! length is the forearm's 0.146 H, its centre of mass lies 0.682 of that
//! length from the elbow, and its radius of gyration is 0.468 of it. The link
//! built from [`Segment::ForearmAndHand`] therefore ends at the wrist; the
//! hand's mass and inertia are included, its length is not.
//!
//! # Differences from the lecture's two-link arm
//!
//! The neuromechanics lecture behind `models/two_link.toml` takes its two-link
//! values for a 1.80 m, 75 kg subject from the same book, with a forearm that
//! includes the hand:
//!
//! | value | lecture                | this module (Winter)             |
//! |-------|------------------------|----------------------------------|
//! | m₁    | 2.1 kg = 0.028·M       | 2.1 kg                           |
//! | l₁    | 0.3384 m = 0.188·H     | 0.3348 m = 0.186·H               |
//! | r₁    | 0.1692 m = l₁/2        | 0.14597 m = 0.436·l₁             |
//! | I₁    | 0.025 kg·m²            | 0.02441 kg·m² = m₁·(0.322·l₁)²   |
//! | m₂    | 1.65 kg = 0.022·M      | 1.65 kg                          |
//! | l₂    | 0.4554 m = 0.253·H     | 0.2628 m = 0.146·H (to the wrist)|
//! | r₂    | 0.2277 m = l₂/2        | 0.17923 m = 0.682·l₂             |
//! | I₂    | 0.075 kg·m²            | 0.02496 kg·m² = m₂·(0.468·l₂)²   |
//!
//! The masses agree. The lecture's lengths are not the labelled segment
//! lengths of Fig. 4.1; they equal differences of the landmark heights drawn
//! in it (shoulder 0.818 H − elbow 0.630 H = 0.188 H; elbow 0.630 H −
//! fingertip 0.377 H = 0.253 H, i.e. elbow to fingertip, close to
//! 0.146 H + 0.108 H = 0.254 H). Its centres of mass sit at mid-length. Its I₁
//! matches m₁·(0.322·0.3384 m)² = 0.02493 kg·m²; and its I₂ matches
//! m₂·(0.468·0.4554 m)² = 0.07495 kg·m², which applies the forearm-and-hand
//! radius of gyration to the elbow–fingertip length rather than to the
//! elbow–wrist length it is tabulated for.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use crate::{AngleConvention, DEFAULT_GRAVITY, DampingConvention, FieldError, Link, Model};

/// Name given to the models built by [`arm`].
pub const MODEL_NAME: &str = "anthropometric_arm";

/// A bibliographic reference for a table of segment parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Citation {
    /// Author(s).
    pub author: &'static str,
    /// Book title.
    pub title: &'static str,
    /// Edition.
    pub edition: &'static str,
    /// Publisher.
    pub publisher: &'static str,
    /// Year of publication.
    pub year: u16,
    /// Table holding the mass, centre-of-mass and radius-of-gyration fractions.
    pub table: &'static str,
    /// Figure holding the segment lengths as fractions of body height.
    pub lengths: &'static str,
    /// Page of the table, where it has been checked against a copy.
    pub page: Option<&'static str>,
}

impl fmt::Display for Citation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}, {}, {} ({}, {}), {}",
            self.author, self.title, self.edition, self.publisher, self.year, self.table
        )?;
        if let Some(page) = self.page {
            write!(f, ", p. {page}")?;
        }
        write!(f, "; segment lengths from {}", self.lengths)
    }
}

/// The source of [`WINTER_TABLE_4_1`].
pub const WINTER_2009: Citation = Citation {
    author: "D. A. Winter",
    title: "Biomechanics and Motor Control of Human Movement",
    edition: "4th ed.",
    publisher: "Wiley",
    year: 2009,
    table: "Table 4.1 (Anthropometric Data)",
    lengths: "Fig. 4.1 (after Drillis & Contini)",
    page: None,
};

/// A body segment of the arm, as defined by Winter's Table 4.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Segment {
    /// Glenohumeral (shoulder) axis to elbow axis.
    UpperArm,
    /// Elbow axis to ulnar styloid (wrist).
    Forearm,
    /// Wrist axis to knuckle II of the middle finger; ends the arm.
    Hand,
    /// Forearm and hand as one rigid segment, elbow axis to ulnar styloid;
    /// ends the arm.
    ForearmAndHand,
}

impl Segment {
    /// Every segment, in table order.
    pub const ALL: [Segment; 4] = [
        Segment::UpperArm,
        Segment::Forearm,
        Segment::Hand,
        Segment::ForearmAndHand,
    ];

    /// Name of the segment's link in a model: `upper_arm`, `forearm`, `hand`
    /// or `forearm_and_hand`.
    pub fn name(self) -> &'static str {
        match self {
            Segment::UpperArm => "upper_arm",
            Segment::Forearm => "forearm",
            Segment::Hand => "hand",
            Segment::ForearmAndHand => "forearm_and_hand",
        }
    }

    /// The segment's row of [`WINTER_TABLE_4_1`].
    pub fn data(self) -> &'static SegmentData {
        let row = match self {
            Segment::UpperArm => 0,
            Segment::Forearm => 1,
            Segment::Hand => 2,
            Segment::ForearmAndHand => 3,
        };
        &WINTER_TABLE_4_1[row]
    }

    /// The segment's link for `subject`: mass `μ·M`, length `λ·H`, centre of
    /// mass `c·length`, inertia `mass·(ρ·length)²`, damping 0.
    ///
    /// Fails when the subject is invalid, or when the values it gives are not
    /// valid link values (e.g. an inertia that overflows).
    pub fn link(self, subject: Subject) -> Result<Link, AnthropometricError> {
        let mut model = arm(subject, &[self])?;
        Ok(model.links.remove(0))
    }

    fn proximal(self) -> Joint {
        match self {
            Segment::UpperArm => Joint::Shoulder,
            Segment::Forearm | Segment::ForearmAndHand => Joint::Elbow,
            Segment::Hand => Joint::Wrist,
        }
    }

    /// The joint another segment can be attached at, or `None` when the
    /// segment ends the arm.
    fn distal(self) -> Option<Joint> {
        match self {
            Segment::UpperArm => Some(Joint::Elbow),
            Segment::Forearm => Some(Joint::Wrist),
            Segment::Hand | Segment::ForearmAndHand => None,
        }
    }

    /// Body parts the segment contains, as bits (upper arm, forearm, hand).
    fn parts(self) -> u8 {
        match self {
            Segment::UpperArm => 0b001,
            Segment::Forearm => 0b010,
            Segment::Hand => 0b100,
            Segment::ForearmAndHand => 0b110,
        }
    }
}

impl fmt::Display for Segment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Segment {
    type Err = AnthropometricError;

    /// Parses a segment [name](Segment::name), e.g. `forearm_and_hand`.
    fn from_str(s: &str) -> Result<Segment, AnthropometricError> {
        Segment::ALL
            .into_iter()
            .find(|seg| seg.name() == s)
            .ok_or_else(|| AnthropometricError::UnknownSegment(s.to_string()))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Joint {
    Shoulder,
    Elbow,
    Wrist,
}

impl Joint {
    fn name(self) -> &'static str {
        match self {
            Joint::Shoulder => "shoulder",
            Joint::Elbow => "elbow",
            Joint::Wrist => "wrist",
        }
    }
}

/// One row of the segment table: fractions of body mass `M` and height `H`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentData {
    /// The segment this row describes.
    pub segment: Segment,
    /// Winter's segment definition: proximal / distal end point.
    pub definition: &'static str,
    /// Segment mass / total body mass, `μ = m / M`.
    pub mass_fraction: f64,
    /// Segment length / body height, `λ = l / H`.
    pub length_fraction: f64,
    /// Centre-of-mass distance from the proximal end / segment length,
    /// `c = r / l`.
    pub com_fraction: f64,
    /// Radius of gyration about the centre of mass / segment length,
    /// `ρ = √(I / m) / l`.
    pub gyration_fraction: f64,
}

/// The arm rows of Winter's Table 4.1 with the segment lengths of Fig. 4.1
/// ([`WINTER_2009`]), in [`Segment::ALL`] order.
///
/// | segment          | μ = m/M | λ = l/H | c = r/l | ρ = k/l |
/// |------------------|---------|---------|---------|---------|
/// | upper arm        | 0.028   | 0.186   | 0.436   | 0.322   |
/// | forearm          | 0.016   | 0.146   | 0.430   | 0.303   |
/// | hand             | 0.006   | 0.108   | 0.506   | 0.297   |
/// | forearm and hand | 0.022   | 0.146   | 0.682   | 0.468   |
///
/// The forearm-and-hand row is tabulated over the forearm's length (elbow
/// axis to ulnar styloid), hence λ = 0.146. The hand's length 0.108 H is
/// Fig. 4.1's wrist-to-fingertip length, while its table row is defined up to
/// the knuckle of the middle finger.
pub const WINTER_TABLE_4_1: [SegmentData; 4] = [
    SegmentData {
        segment: Segment::UpperArm,
        definition: "glenohumeral axis / elbow axis",
        mass_fraction: 0.028,
        length_fraction: 0.186,
        com_fraction: 0.436,
        gyration_fraction: 0.322,
    },
    SegmentData {
        segment: Segment::Forearm,
        definition: "elbow axis / ulnar styloid",
        mass_fraction: 0.016,
        length_fraction: 0.146,
        com_fraction: 0.430,
        gyration_fraction: 0.303,
    },
    SegmentData {
        segment: Segment::Hand,
        definition: "wrist axis / knuckle II middle finger",
        mass_fraction: 0.006,
        length_fraction: 0.108,
        com_fraction: 0.506,
        gyration_fraction: 0.297,
    },
    SegmentData {
        segment: Segment::ForearmAndHand,
        definition: "elbow axis / ulnar styloid",
        mass_fraction: 0.022,
        length_fraction: 0.146,
        com_fraction: 0.682,
        gyration_fraction: 0.468,
    },
];

/// The person an arm is scaled to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subject {
    /// Body height `H` in m; finite and > 0.
    pub height: f64,
    /// Body mass `M` in kg; finite and > 0.
    pub mass: f64,
}

impl Subject {
    /// A subject of the given body height (m) and mass (kg), both finite and
    /// > 0.
    pub fn new(height: f64, mass: f64) -> Result<Subject, AnthropometricError> {
        let subject = Subject { height, mass };
        subject.check()?;
        Ok(subject)
    }

    /// Checks that height and mass are finite and > 0.
    pub fn check(&self) -> Result<(), AnthropometricError> {
        if !(self.height.is_finite() && self.height > 0.0) {
            return Err(AnthropometricError::InvalidHeight(self.height));
        }
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(AnthropometricError::InvalidMass(self.mass));
        }
        Ok(())
    }
}

/// Why an anthropometric arm could not be built or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnthropometricError {
    /// The body height is not a finite number > 0.
    #[error("body height must be a finite number > 0 m, got {}", num(*.0))]
    InvalidHeight(f64),
    /// The body mass is not a finite number > 0.
    #[error("body mass must be a finite number > 0 kg, got {}", num(*.0))]
    InvalidMass(f64),
    /// The segment list is empty.
    #[error("an arm needs at least one segment, got none")]
    NoSegments,
    /// A segment name that is not one of [`Segment::name`]'s.
    #[error("unknown segment {0:?}; expected upper_arm, forearm, hand or forearm_and_hand")]
    UnknownSegment(String),
    /// The same segment is listed twice (positions are 1-based).
    #[error("segment {segment} is listed twice, at positions {first} and {second}")]
    DuplicateSegment {
        /// The repeated segment.
        segment: Segment,
        /// Its first position.
        first: usize,
        /// Its second position.
        second: usize,
    },
    /// Two segments contain the same body part, e.g. `forearm` and
    /// `forearm_and_hand`.
    #[error("segments {first} and {second} overlap: both contain the {part}")]
    OverlappingSegments {
        /// The earlier segment.
        first: Segment,
        /// The later segment.
        second: Segment,
        /// A body part both contain.
        part: &'static str,
    },
    /// A segment does not start where the one before it ends, e.g. a hand
    /// before a forearm (`position` is the 1-based position of `next`).
    #[error("{}", not_a_chain(*.previous, *.next, *.position))]
    NotAChain {
        /// The segment before.
        previous: Segment,
        /// The segment that cannot follow it.
        next: Segment,
        /// 1-based position of `next` in the list.
        position: usize,
    },
    /// The subject is valid but so extreme that the scaled values are not
    /// valid link values (e.g. an inertia that overflows to infinity).
    #[error(
        "body height {} m and mass {} kg give an invalid model: {}",
        num(.subject.height), num(.subject.mass), join(.problems)
    )]
    OutOfRange {
        /// The subject.
        subject: Subject,
        /// What the model's validation found.
        problems: Vec<FieldError>,
    },
    /// The model file could not be written.
    #[error("cannot write {path}: {message}")]
    Io {
        /// The file's path.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

fn not_a_chain(previous: Segment, next: Segment, position: usize) -> String {
    let head = format!("segment {next} (position {position}) cannot follow {previous}");
    match previous.distal() {
        None => format!("{head}: {previous} ends the arm"),
        Some(end) => format!(
            "{head}: {previous} ends at the {}, {next} starts at the {}",
            end.name(),
            next.proximal().name()
        ),
    }
}

/// `v` for a message ([`crate::human`]: `1.8`, `75`, `1e200`).
fn num(v: f64) -> String {
    crate::human(v).to_string()
}

fn join(problems: &[FieldError]) -> String {
    problems
        .iter()
        .map(|p| p.message.as_str())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Checks that `segments` form one arm: not empty, no segment twice, no two
/// sharing a body part, each starting at the joint where the previous one
/// ends (`hand` and `forearm_and_hand` end the arm). The first segment may
/// start at any joint.
pub fn check_chain(segments: &[Segment]) -> Result<(), AnthropometricError> {
    if segments.is_empty() {
        return Err(AnthropometricError::NoSegments);
    }
    for (j, &later) in segments.iter().enumerate() {
        for (i, &earlier) in segments[..j].iter().enumerate() {
            if earlier == later {
                return Err(AnthropometricError::DuplicateSegment {
                    segment: later,
                    first: i + 1,
                    second: j + 1,
                });
            }
            let shared = earlier.parts() & later.parts();
            if shared != 0 {
                let part = if shared & 0b010 != 0 {
                    "forearm"
                } else if shared & 0b100 != 0 {
                    "hand"
                } else {
                    "upper arm"
                };
                return Err(AnthropometricError::OverlappingSegments {
                    first: earlier,
                    second: later,
                    part,
                });
            }
        }
    }
    for (i, pair) in segments.windows(2).enumerate() {
        let (previous, next) = (pair[0], pair[1]);
        if previous.distal() != Some(next.proximal()) {
            return Err(AnthropometricError::NotAChain {
                previous,
                next,
                position: i + 2,
            });
        }
    }
    Ok(())
}

/// The arm of `subject` made of `segments`, base first.
///
/// Link `i` is named after its segment and has mass `μ·M`, length `λ·H`,
/// centre of mass `c·length`, inertia about the centre of mass
/// `mass·(ρ·length)²` (each to 15 significant digits) and damping 0
/// ([`WINTER_TABLE_4_1`]); angles are
/// relative and gravity is [`DEFAULT_GRAVITY`]. The model is named
/// [`MODEL_NAME`].
///
/// Fails on an invalid subject ([`Subject::check`]), a segment list that is
/// not one arm ([`check_chain`]), or values the model's validation rejects.
pub fn arm(subject: Subject, segments: &[Segment]) -> Result<Model, AnthropometricError> {
    /// Significant digits of the link values: the roundoff of a product lies in the 17th.
    const DIGITS: usize = 15;
    subject.check()?;
    check_chain(segments)?;
    let links = segments
        .iter()
        .map(|&segment| {
            let row = segment.data();
            // Each product is rounded to DIGITS significant digits: the table's fractions
            // have four, and the model file then reads `com = 0.1459728`, not the product's
            // `0.14597279999999999`.
            let round = |x: f64| crate::rounded(x, DIGITS).0;
            let mass = row.mass_fraction * subject.mass;
            let length = row.length_fraction * subject.height;
            let gyration = row.gyration_fraction * length;
            Link {
                name: segment.name().to_string(),
                mass: round(mass),
                length: round(length),
                com: round(row.com_fraction * length),
                inertia: round(mass * gyration * gyration),
                damping: 0.0,
            }
        })
        .collect();
    let model = Model {
        name: MODEL_NAME.to_string(),
        gravity: DEFAULT_GRAVITY,
        angles: AngleConvention::Relative,
        damping: DampingConvention::Relative,
        links,
    };
    model
        .validate()
        .map_err(|problems| AnthropometricError::OutOfRange { subject, problems })?;
    Ok(model)
}

/// The model file of [`arm`]`(subject, segments)`: a header comment citing
/// [`WINTER_2009`], the subject's height and mass and each segment's
/// fractions, followed by [`Model::to_toml_string`]. Reading it back with
/// [`Model::from_toml_str`] gives the same model.
pub fn arm_toml(subject: Subject, segments: &[Segment]) -> Result<String, AnthropometricError> {
    let model = arm(subject, segments)?;
    Ok(with_header(&model, subject, segments))
}

/// Writes [`arm_toml`]`(subject, segments)` to `path` and returns the model.
pub fn write_arm_file(
    path: &Path,
    subject: Subject,
    segments: &[Segment],
) -> Result<Model, AnthropometricError> {
    let model = arm(subject, segments)?;
    std::fs::write(path, with_header(&model, subject, segments)).map_err(|e| {
        AnthropometricError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    })?;
    Ok(model)
}

fn with_header(model: &Model, subject: Subject, segments: &[Segment]) -> String {
    let names: Vec<&str> = segments.iter().map(|s| s.name()).collect();
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str("# ");
        out.push_str(&s);
        out.push('\n');
    };
    line(format!("Anthropometric arm: {}", names.join(", ")));
    line(format!(
        "Subject: body height H = {} m, body mass M = {} kg",
        num(subject.height),
        num(subject.mass)
    ));
    line(format!("Segment parameters: {WINTER_2009}"));
    line("mass = mu*M, length = lambda*H, com = c*length, inertia = mass*(rho*length)^2".into());
    for &segment in segments {
        let row = segment.data();
        line(format!(
            "  {} ({}): mu = {}, lambda = {}, c = {}, rho = {}",
            segment.name(),
            row.definition,
            row.mass_fraction,
            row.length_fraction,
            row.com_fraction,
            row.gyration_fraction
        ));
        if segment == Segment::ForearmAndHand {
            line(
                "    (the link ends at the wrist; the hand's mass and inertia are included)".into(),
            );
        }
    }
    out.push('\n');
    out.push_str(&model.to_toml_string());
    out
}
