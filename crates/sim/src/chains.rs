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
