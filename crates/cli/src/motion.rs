//! One adapter for the motion commands (`simulate`, `plan`, `track`, `inverse`): written once,
//! generic over the arm, its number of joints `N` and its hand's dimension `D` (2 for a planar
//! arm, 3 for a spatial chain), run on a planar model's generated arm or a spatial model's
//! compiled (or reference) arm.

use armdyn::jit::select::SpatialArms;
use armdyn_generated::select::{DerivativeArm, GeneratedArm};
use armdyn_plan::MotionArm;

use crate::arms::{ArmInfo, SpatialTask, Task};
use crate::compiled::Engine;
use crate::failure::Failure;
use crate::integrate::{Analytic, Integrate, Numeric};

/// A motion command on any arm.
pub trait MotionTask {
    /// The implementation a spatial chain runs on (the compiled one unless the command says
    /// otherwise).
    fn engine(&self) -> Engine {
        Engine::Compiled
    }

    /// Runs the command on `arm`: `N` joints, the hand in `D` dimensions, integrated with `J`
    /// (the generated derivatives' Jacobian where the arm has them, else finite differences).
    fn run<J, A, const N: usize, const D: usize>(
        self,
        arm: A,
        info: &ArmInfo,
    ) -> Result<(), Failure>
    where
        J: Integrate<A, N, D>,
        A: MotionArm<N, D>;
}

/// A [`MotionTask`] as the planar [`Task`] and the spatial [`SpatialTask`].
pub struct Motion<T>(pub T);

impl<T: MotionTask> Task for Motion<T> {
    type Output = ();

    fn run<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: GeneratedArm<N>,
    {
        self.0.run::<Numeric, A, N, 2>(arm, info)
    }

    fn run_with_derivatives<A, const N: usize>(self, arm: A, info: &ArmInfo) -> Result<(), Failure>
    where
        A: DerivativeArm<N>,
    {
        self.0.run::<Analytic, A, N, 2>(arm, info)
    }
}

impl<T: MotionTask> SpatialTask for Motion<T> {
    type Output = ();

    fn engine(&self) -> Engine {
        self.0.engine()
    }

    fn run_spatial<const N: usize>(
        self,
        arms: SpatialArms<'static, N>,
        info: &ArmInfo,
    ) -> Result<(), Failure> {
        match self.0.engine() {
            Engine::Compiled => self
                .0
                .run::<Numeric, _, N, 3>(crate::arms::compiled(&arms)?, info),
            Engine::Reference => self.0.run::<Numeric, _, N, 3>(arms.chain, info),
        }
    }
}
