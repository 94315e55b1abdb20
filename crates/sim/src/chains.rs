//! The arm's chain of points at every row of a trajectory table: what pictures and
//! animations of a run draw.
//!
//! Row `r` gives the joint coordinates `q(t_r)` (columns `q1…qn`); its chain is the base
//! (the origin), the origin of every joint's child frame and the hand (tip), by the arm's
//! forward kinematics.

use armdyn_model::SpatialModel;
use armdyn_runtime::PlanarArm;
use armdyn_runtime::nalgebra::SVector;

use crate::{ReadError, Table};

/// A table whose rows cannot be turned into chains.
#[derive(Debug, thiserror::Error)]
pub enum ChainError {
    /// The table lacks the joint columns, or has another number of joints than the arm.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A joint coordinate is NaN or infinite.
    #[error("{file}:{line}: q{joint} = {value} is not finite")]
    NonFinite {
        /// The file.
        file: String,
        /// Its line (the header is line 1).
        line: u64,
        /// The joint, from 1.
        joint: usize,
        /// The value.
        value: f64,
    },
}

/// The chain at one row: its time and the points base → joints → hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain<P> {
    /// Time in s.
    pub t: f64,
    /// Base first, hand last.
    pub points: Vec<P>,
}

/// The joint coordinates of every row, checked to be finite.
fn rows(table: &Table, n: usize) -> Result<Vec<Vec<f64>>, ChainError> {
    table.expect_joints(n)?;
    let q: Vec<&[f64]> = (1..=n)
        .map(|i| table.require(&format!("q{i}")))
        .collect::<Result<_, _>>()?;
    (0..table.len())
        .map(|r| {
            let angles: Vec<f64> = q.iter().map(|c| c[r]).collect();
            match angles.iter().position(|v| !v.is_finite()) {
                Some(i) => Err(ChainError::NonFinite {
                    file: table.file().to_string(),
                    line: table.lines().get(r).copied().unwrap_or(r as u64 + 2),
                    joint: i + 1,
                    value: angles[i],
                }),
                None => Ok(angles),
            }
        })
        .collect()
}

/// The planar chain at every row: the base `(0, 0)`, then
/// [`PlanarArm::joint_positions`] (joints 2…n and the hand).
pub fn planar_chains<A: PlanarArm<f64, N>, const N: usize>(
    table: &Table,
    arm: &A,
) -> Result<Vec<Chain<(f64, f64)>>, ChainError> {
    let rows = rows(table, N)?;
    Ok(rows
        .iter()
        .zip(table.t())
        .map(|(q, &t)| {
            let q = SVector::<f64, N>::from_column_slice(q);
            let mut points = vec![(0.0, 0.0)];
            points.extend(arm.joint_positions(&q).iter().map(|p| (p.x, p.y)));
            Chain { t, points }
        })
        .collect())
}

/// The spatial chain at every row: the base `[0, 0, 0]`, the origin of every joint's child
/// frame ([`SpatialModel::forward_kinematics`], fixed frames included) and the tip
/// ([`SpatialModel::tip_pose`]).
pub fn spatial_chains(
    table: &Table,
    model: &SpatialModel,
) -> Result<Vec<Chain<[f64; 3]>>, ChainError> {
    let rows = rows(table, model.dof())?;
    Ok(rows
        .iter()
        .zip(table.t())
        .map(|(q, &t)| {
            let mut points = vec![[0.0; 3]];
            points.extend(
                model
                    .forward_kinematics(q)
                    .iter()
                    .map(|p| <[f64; 3]>::from(p.translation.vector)),
            );
            points.push(<[f64; 3]>::from(model.tip_pose(q).translation.vector));
            Chain { t, points }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use armdyn_runtime::reference::TwoLinkClosedForm;

    fn table(text: &str) -> Table {
        Table::read(text.as_bytes(), "run.csv").unwrap()
    }

    #[test]
    fn planar_chains_are_base_elbow_hand_of_every_row() {
        // The lecture's arm hangs at q = 0: elbow (l₁ sin q₁, −l₁ cos q₁), hand that plus
        // (l₂ sin(q₁+q₂), −l₂ cos(q₁+q₂)), l₁ = 0.3384 m, l₂ = 0.4554 m.
        let rows = table("t,q1,q2\n0,0,0\n0.5,1.5707963267948966,0\n1,0.5,-1\n");
        let chains = planar_chains(&rows, &TwoLinkClosedForm::<f64>::default()).unwrap();
        assert_eq!(chains.len(), 3);
        let (l1, l2) = (0.3384, 0.4554);
        for (chain, (t, q1, q2)) in chains.iter().zip([
            (0.0, 0.0, 0.0),
            (0.5, std::f64::consts::FRAC_PI_2, 0.0),
            (1.0, 0.5, -1.0),
        ]) {
            let f64_close = |a: (f64, f64), b: (f64, f64)| {
                assert!(
                    (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15,
                    "{a:?} {b:?}"
                )
            };
            assert_eq!(chain.t, t);
            assert_eq!(chain.points.len(), 3);
            f64_close(chain.points[0], (0.0, 0.0));
            let elbow = (l1 * f64::sin(q1), -l1 * f64::cos(q1));
            f64_close(chain.points[1], elbow);
            f64_close(
                chain.points[2],
                (
                    elbow.0 + l2 * f64::sin(q1 + q2),
                    elbow.1 - l2 * f64::cos(q1 + q2),
                ),
            );
        }
    }

    #[test]
    fn bad_rows_are_named() {
        let arm = TwoLinkClosedForm::<f64>::default();
        let nan = table("t,q1,q2\n0,0,0\n1,NaN,0\n");
        let e = planar_chains(&nan, &arm).unwrap_err();
        assert_eq!(e.to_string(), "run.csv:3: q1 = NaN is not finite");
        let three = table("t,q1,q2,q3\n0,0,0,0\n");
        let e = planar_chains(&three, &arm).unwrap_err();
        assert!(
            matches!(
                e,
                ChainError::Read(ReadError::WrongJointCount {
                    expected: 2,
                    found: 3,
                    ..
                })
            ),
            "{e}"
        );
    }
}
