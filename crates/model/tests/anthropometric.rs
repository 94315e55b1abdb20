//! Anthropometric arms: the table's fractions are reproduced, the lecture's
//! masses come out, bad subjects and segment lists are rejected with errors
//! naming the bad value, and written files read back to the same model.

use armdyn_model::anthropometric::{
    AnthropometricError, MODEL_NAME, Segment, Subject, WINTER_2009, WINTER_TABLE_4_1, arm,
    arm_toml, check_chain, write_arm_file,
};
use armdyn_model::{AngleConvention, DEFAULT_GRAVITY, Model};
use proptest::prelude::*;

use Segment::{Forearm, ForearmAndHand, Hand, UpperArm};

const LECTURE: Subject = Subject {
    height: 1.80,
    mass: 75.0,
};

/// Every valid arm, base first.
const CHAINS: &[&[Segment]] = &[
    &[UpperArm],
    &[Forearm],
    &[Hand],
    &[ForearmAndHand],
    &[UpperArm, Forearm],
    &[UpperArm, ForearmAndHand],
    &[Forearm, Hand],
    &[UpperArm, Forearm, Hand],
];

fn assert_near(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-12, "{what}: {a} != {b}");
}

/// The link values, divided back by the subject, give the table's fractions.
fn assert_fractions(model: &Model, subject: Subject, segments: &[Segment]) {
    assert_eq!(model.links.len(), segments.len());
    for (link, &segment) in model.links.iter().zip(segments) {
        let row = segment.data();
        let what = |q: &str| {
            format!(
                "{segment} {q} (H = {}, M = {})",
                subject.height, subject.mass
            )
        };
        assert_eq!(link.name, segment.name());
        assert_near(link.mass / subject.mass, row.mass_fraction, &what("mass"));
        assert_near(
            link.length / subject.height,
            row.length_fraction,
            &what("length"),
        );
        assert_near(link.com / link.length, row.com_fraction, &what("com"));
        assert_near(
            (link.inertia / link.mass).sqrt() / link.length,
            row.gyration_fraction,
            &what("radius of gyration"),
        );
        assert_eq!(link.damping, 0.0);
    }
}

#[test]
fn table_values() {
    let rows: Vec<(Segment, f64, f64, f64, f64)> = WINTER_TABLE_4_1
        .iter()
        .map(|r| {
            (
                r.segment,
                r.mass_fraction,
                r.length_fraction,
                r.com_fraction,
                r.gyration_fraction,
            )
        })
        .collect();
    assert_eq!(
        rows,
        [
            (UpperArm, 0.028, 0.186, 0.436, 0.322),
            (Forearm, 0.016, 0.146, 0.430, 0.303),
            (Hand, 0.006, 0.108, 0.506, 0.297),
            (ForearmAndHand, 0.022, 0.146, 0.682, 0.468),
        ]
    );
    for segment in Segment::ALL {
        assert_eq!(segment.data().segment, segment);
    }
    assert_eq!(WINTER_2009.year, 2009);
    assert_eq!(WINTER_2009.edition, "4th ed.");
    assert!(WINTER_2009.table.starts_with("Table 4.1"));
    assert_eq!(
        WINTER_2009.to_string(),
        "D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed. (Wiley, 2009), \
         Table 4.1 (Anthropometric Data); segment lengths from Fig. 4.1 (after Drillis & Contini)"
    );
}

#[test]
fn fractions_reproduced_for_every_chain() {
    for &segments in CHAINS {
        let model = arm(LECTURE, segments).unwrap();
        assert_eq!(model.name, MODEL_NAME);
        assert_eq!(model.gravity, DEFAULT_GRAVITY);
        assert_eq!(model.angles, AngleConvention::Relative);
        assert_fractions(&model, LECTURE, segments);
        assert_eq!(model.validate(), Ok(()));
    }
}

#[test]
fn lecture_subject() {
    let model = arm(LECTURE, &[UpperArm, ForearmAndHand]).unwrap();
    let [upper, lower] = &model.links[..] else {
        panic!("two links expected, got {}", model.links.len());
    };
    // The lecture's m₁ and m₂.
    assert_near(upper.mass, 2.1, "m1");
    assert_near(lower.mass, 1.65, "m2");
    // Winter's lengths, centres of mass and inertias (the lecture's differ;
    // see the module documentation).
    assert_near(upper.length, 0.3348, "l1");
    assert_near(upper.com, 0.436 * 0.3348, "r1");
    assert_near(upper.inertia, 2.1 * (0.322 * 0.3348f64).powi(2), "I1");
    assert!(
        (upper.inertia - 0.024406).abs() < 1e-6,
        "I1 = {}",
        upper.inertia
    );
    assert_near(lower.length, 0.2628, "l2");
    assert_near(lower.com, 0.682 * 0.2628, "r2");
    assert!(
        (lower.inertia - 0.024959).abs() < 1e-6,
        "I2 = {}",
        lower.inertia
    );
    // The lecture's I₂ = 0.075 is Winter's ρ applied to the elbow–fingertip
    // length 0.4554 m.
    assert!((1.65 * (0.468 * 0.4554f64).powi(2) - 0.075).abs() < 1e-4);
}

#[test]
fn link_of_one_segment() {
    let hand = Hand.link(LECTURE).unwrap();
    assert_eq!(hand, arm(LECTURE, &[Hand]).unwrap().links[0]);
    assert_near(hand.mass, 0.45, "hand mass");
    assert_eq!(
        Forearm.link(Subject {
            height: -1.0,
            mass: 75.0
        }),
        Err(AnthropometricError::InvalidHeight(-1.0))
    );
}

#[test]
fn segment_names() {
    for segment in Segment::ALL {
        assert_eq!(segment.name().parse::<Segment>(), Ok(segment));
        assert_eq!(segment.to_string(), segment.name());
    }
    let err = "elbow".parse::<Segment>().unwrap_err();
    assert_eq!(err, AnthropometricError::UnknownSegment("elbow".into()));
    assert_eq!(
        err.to_string(),
        "unknown segment \"elbow\"; expected upper_arm, forearm, hand or forearm_and_hand"
    );
}

#[test]
fn bad_subjects() {
    let cases = [
        (
            0.0,
            75.0,
            "body height must be a finite number > 0 m, got 0",
        ),
        (
            -1.8,
            75.0,
            "body height must be a finite number > 0 m, got -1.8",
        ),
        (
            f64::NAN,
            75.0,
            "body height must be a finite number > 0 m, got NaN",
        ),
        (
            f64::INFINITY,
            75.0,
            "body height must be a finite number > 0 m, got inf",
        ),
        (1.8, 0.0, "body mass must be a finite number > 0 kg, got 0"),
        (
            1.8,
            -75.0,
            "body mass must be a finite number > 0 kg, got -75",
        ),
        (
            1.8,
            f64::NEG_INFINITY,
            "body mass must be a finite number > 0 kg, got -inf",
        ),
        (
            1.8,
            f64::NAN,
            "body mass must be a finite number > 0 kg, got NaN",
        ),
    ];
    for (height, mass, message) in cases {
        let err = Subject::new(height, mass).unwrap_err();
        assert_eq!(err.to_string(), message);
        let subject = Subject { height, mass };
        let err = arm(subject, &[UpperArm]).unwrap_err();
        assert_eq!(err.to_string(), message);
        if height.is_finite() && height <= 0.0 {
            assert_eq!(err, AnthropometricError::InvalidHeight(height));
        }
        if mass.is_finite() && mass <= 0.0 {
            assert_eq!(err, AnthropometricError::InvalidMass(mass));
        }
    }
}

#[test]
fn bad_segment_lists() {
    let cases: &[(&[Segment], AnthropometricError, &str)] = &[
        (
            &[],
            AnthropometricError::NoSegments,
            "an arm needs at least one segment, got none",
        ),
        (
            &[UpperArm, Forearm, UpperArm],
            AnthropometricError::DuplicateSegment {
                segment: UpperArm,
                first: 1,
                second: 3,
            },
            "segment upper_arm is listed twice, at positions 1 and 3",
        ),
        (
            &[Forearm, Forearm],
            AnthropometricError::DuplicateSegment {
                segment: Forearm,
                first: 1,
                second: 2,
            },
            "segment forearm is listed twice, at positions 1 and 2",
        ),
        (
            &[UpperArm, Forearm, ForearmAndHand],
            AnthropometricError::OverlappingSegments {
                first: Forearm,
                second: ForearmAndHand,
                part: "forearm",
            },
            "segments forearm and forearm_and_hand overlap: both contain the forearm",
        ),
        (
            &[ForearmAndHand, Hand],
            AnthropometricError::OverlappingSegments {
                first: ForearmAndHand,
                second: Hand,
                part: "hand",
            },
            "segments forearm_and_hand and hand overlap: both contain the hand",
        ),
        (
            &[Hand, Forearm],
            AnthropometricError::NotAChain {
                previous: Hand,
                next: Forearm,
                position: 2,
            },
            "segment forearm (position 2) cannot follow hand: hand ends the arm",
        ),
        (
            &[Forearm, UpperArm],
            AnthropometricError::NotAChain {
                previous: Forearm,
                next: UpperArm,
                position: 2,
            },
            "segment upper_arm (position 2) cannot follow forearm: \
             forearm ends at the wrist, upper_arm starts at the shoulder",
        ),
        (
            &[UpperArm, Hand],
            AnthropometricError::NotAChain {
                previous: UpperArm,
                next: Hand,
                position: 2,
            },
            "segment hand (position 2) cannot follow upper_arm: \
             upper_arm ends at the elbow, hand starts at the wrist",
        ),
        (
            &[ForearmAndHand, UpperArm],
            AnthropometricError::NotAChain {
                previous: ForearmAndHand,
                next: UpperArm,
                position: 2,
            },
            "segment upper_arm (position 2) cannot follow forearm_and_hand: \
             forearm_and_hand ends the arm",
        ),
    ];
    for (segments, expected, message) in cases {
        let err = arm(LECTURE, segments).unwrap_err();
        assert_eq!(&err, expected, "{segments:?}");
        assert_eq!(err.to_string(), *message, "{segments:?}");
        assert_eq!(check_chain(segments).unwrap_err(), err);
        assert!(arm_toml(LECTURE, segments).is_err());
    }
}

#[test]
fn extreme_subject_is_an_error_not_a_panic() {
    // Valid inputs whose inertia overflows: m·(ρ·l)² = ∞.
    let subject = Subject {
        height: 1e200,
        mass: 1e10,
    };
    let err = arm(subject, &[UpperArm]).unwrap_err();
    let AnthropometricError::OutOfRange { problems, .. } = &err else {
        panic!("expected OutOfRange, got {err:?}");
    };
    // The length 0.186·H is beyond the bound on model values, and the inertia overflows.
    let fields: Vec<&str> = problems.iter().map(|p| p.field.as_str()).collect();
    assert!(fields.contains(&"links[1].length"), "{fields:?}");
    assert!(fields.contains(&"links[1].inertia"), "{fields:?}");
    let text = err.to_string();
    assert!(
        text.starts_with("body height 1e200 m and mass 10000000000 kg give an invalid model: ")
    );
    assert!(
        text.contains("links[1].inertia must be finite, got inf"),
        "{text}"
    );
    // A mass that underflows to 0 kg.
    let err = arm(
        Subject {
            height: 1.8,
            mass: 5e-324,
        },
        &[Hand],
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("links[1].mass must be > 0 kg, got 0"),
        "{err}"
    );
}

#[test]
fn written_file_round_trips() {
    let segments = [UpperArm, ForearmAndHand];
    let text = arm_toml(LECTURE, &segments).unwrap();
    let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('#')).collect();
    assert_eq!(
        header[0],
        "# Anthropometric arm: upper_arm, forearm_and_hand"
    );
    assert_eq!(
        header[1],
        "# Subject: body height H = 1.8 m, body mass M = 75 kg"
    );
    assert!(header[2].contains("D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed. (Wiley, 2009), Table 4.1"), "{}", header[2]);
    assert!(header[2].contains("Fig. 4.1"));
    assert!(header.iter().any(|l| l
        .contains("upper_arm (glenohumeral axis / elbow axis): mu = 0.028, lambda = 0.186, c = 0.436, rho = 0.322")));
    assert!(header.iter().any(|l| l
        .contains("forearm_and_hand (elbow axis / ulnar styloid): mu = 0.022, lambda = 0.146, c = 0.682, rho = 0.468")));
    assert!(header.iter().any(|l| l.contains("ends at the wrist")));

    let model = arm(LECTURE, &segments).unwrap();
    assert_eq!(Model::from_toml_str(&text, "arm.toml").unwrap(), model);
    // Products of the table's four-digit fractions are written without roundoff tails:
    // c·λ·H = 0.436 · 0.186 · 1.8 m, not 0.14597279999999999.
    assert!(text.contains("\ncom = 0.1459728\n"), "{text}");
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        if let Some((_, v)) = line.split_once(" = ")
            && v.parse::<f64>().is_ok()
        {
            let mantissa = v.split(['e', 'E']).next().unwrap_or(v);
            let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
            assert!(digits.trim_start_matches('0').len() <= 15, "{line}");
        }
    }

    let dir = std::env::temp_dir().join(format!("armdyn-anthropometric-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("lecture_arm.toml");
    let written = write_arm_file(&path, LECTURE, &segments).unwrap();
    assert_eq!(written, model);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    assert_eq!(Model::from_file(&path).unwrap(), model);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unwritable_path_is_an_error() {
    let path = std::env::temp_dir()
        .join(format!("armdyn-no-such-dir-{}", std::process::id()))
        .join("arm.toml");
    let err = write_arm_file(&path, LECTURE, &[UpperArm]).unwrap_err();
    let AnthropometricError::Io { path: p, .. } = &err else {
        panic!("expected Io, got {err:?}");
    };
    assert_eq!(p, &path.display().to_string());
    assert!(
        err.to_string()
            .starts_with(&format!("cannot write {}: ", path.display()))
    );
}

fn chain() -> impl Strategy<Value = &'static [Segment]> {
    prop::sample::select(CHAINS)
}

fn segment() -> impl Strategy<Value = Segment> {
    prop::sample::select(&Segment::ALL[..])
}

proptest! {
    #[test]
    fn random_subjects(height in 0.5f64..2.5, mass in 10.0f64..250.0, segments in chain()) {
        let subject = Subject::new(height, mass).unwrap();
        let model = arm(subject, segments).unwrap();
        assert_fractions(&model, subject, segments);
        let text = arm_toml(subject, segments).unwrap();
        prop_assert_eq!(Model::from_toml_str(&text, "arm.toml").unwrap(), model);
    }

    #[test]
    fn wide_range_subjects(
        height_exp in -6.0f64..6.0,
        mass_exp in -6.0f64..6.0,
        segments in chain(),
    ) {
        let subject = Subject::new(10f64.powf(height_exp), 10f64.powf(mass_exp)).unwrap();
        let model = arm(subject, segments).unwrap();
        for (link, &segment) in model.links.iter().zip(segments) {
            let row = segment.data();
            let rel = |a: f64, b: f64| ((a - b) / b).abs() <= 1e-12;
            prop_assert!(rel(link.mass / subject.mass, row.mass_fraction));
            prop_assert!(rel(link.length / subject.height, row.length_fraction));
            prop_assert!(rel(link.com / link.length, row.com_fraction));
            prop_assert!(rel((link.inertia / link.mass).sqrt() / link.length, row.gyration_fraction));
        }
        let text = arm_toml(subject, segments).unwrap();
        prop_assert_eq!(Model::from_toml_str(&text, "arm.toml").unwrap(), model);
    }

    /// Any numbers and any segment list: an error or a valid model, never a
    /// panic; a model exactly when the subject is valid and the list is one
    /// of the chains.
    #[test]
    fn anything_goes(
        height in any::<f64>(),
        mass in any::<f64>(),
        segments in prop::collection::vec(segment(), 0..6),
    ) {
        let subject = Subject { height, mass };
        match arm(subject, &segments) {
            Ok(model) => {
                prop_assert!(subject.check().is_ok());
                prop_assert!(CHAINS.contains(&&segments[..]));
                prop_assert_eq!(model.validate(), Ok(()));
            }
            Err(AnthropometricError::OutOfRange { .. }) => {
                prop_assert!(subject.check().is_ok());
                prop_assert!(CHAINS.contains(&&segments[..]));
            }
            Err(AnthropometricError::InvalidHeight(h)) => {
                prop_assert!(!(h > 0.0 && h.is_finite()));
            }
            Err(AnthropometricError::InvalidMass(m)) => {
                prop_assert!(!(m > 0.0 && m.is_finite()));
                prop_assert!(height > 0.0 && height.is_finite());
            }
            Err(_) => {
                prop_assert!(subject.check().is_ok());
                prop_assert!(!CHAINS.contains(&&segments[..]));
            }
        }
    }
}
