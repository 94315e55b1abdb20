//! Spatial vectors and rigid-body inertias in Plücker coordinates at the base origin `O`
//! (Featherstone 2008, ch. 2), the few operations the algorithms need.

use nalgebra::{Matrix3, RealField, Vector3, Vector6};

/// A spatial motion `(ω; v)`: angular velocity `ω` and the velocity `v` of the body point at `O`
/// (the velocity of a point `p` is `v + ω × p`). Also used for accelerations and for joint
/// motion subspaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Motion<T: RealField + Copy> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

/// A spatial force `(n; f)`: the moment `n` about `O` and the force `f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Force<T: RealField + Copy> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

impl<T: RealField + Copy> Motion<T> {
    pub fn zero() -> Self {
        Motion {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }

    pub fn scale(&self, s: T) -> Self {
        Motion {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }

    pub fn add(&self, o: &Self) -> Self {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }

    /// The motion cross product `ν × μ = (ω × ω'; ω × v' + v × ω')`, the rate of change of a
    /// motion `μ` fixed in a body that moves with `ν`.
    pub fn cross(&self, o: &Self) -> Self {
        Motion {
            ang: self.ang.cross(&o.ang),
            lin: self.ang.cross(&o.lin) + self.lin.cross(&o.ang),
        }
    }

    /// The force cross product `ν ×* f = (ω × n + v × f; ω × f)`, the rate of change of a force
    /// fixed in a body that moves with `ν`.
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// The power `ν · f = ω · n + v · f`.
    pub fn dot(&self, f: &Force<T>) -> T {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    /// The velocity `v + ω × p` of the body point at `p`.
    pub fn point_velocity(&self, p: &Vector3<T>) -> Vector3<T> {
        self.lin + self.ang.cross(p)
    }

    pub fn to_vector(self) -> Vector6<T> {
        Vector6::new(
            self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z,
        )
    }
}

impl<T: RealField + Copy> Force<T> {
    pub fn zero() -> Self {
        Force {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }

    pub fn add(&self, o: &Self) -> Self {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }

    pub fn to_vector(self) -> Vector6<T> {
        Vector6::new(
            self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z,
        )
    }
}

/// The spatial inertia of a rigid body (or a rigid composite of bodies) at `O`: mass `m`, first
/// moment `h = m c` (`c` the centre of mass) and rotational inertia about `O`,
/// `I_O = I_c + m (|c|² 1 − c cᵀ)` (parallel axis theorem).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RigidInertia<T: RealField + Copy> {
    pub mass: T,
    pub h: Vector3<T>,
    pub rot: Matrix3<T>,
}

impl<T: RealField + Copy> RigidInertia<T> {
    pub fn zero() -> Self {
        RigidInertia {
            mass: T::zero(),
            h: Vector3::zeros(),
            rot: Matrix3::zeros(),
        }
    }

    /// A body of mass `m` with centre of mass `c` and inertia `I_c` about it (base frame).
    pub fn from_body(mass: T, com: &Vector3<T>, inertia_com: &Matrix3<T>) -> Self {
        let parallel = Matrix3::identity() * com.norm_squared() - com * com.transpose();
        RigidInertia {
            mass,
            h: com * mass,
            rot: inertia_com + parallel * mass,
        }
    }

    pub fn add(&self, o: &Self) -> Self {
        RigidInertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            rot: self.rot + o.rot,
        }
    }

    /// The momentum `I ν = (I_O ω + h × v; m v − h × ω)`: the angular momentum about `O` and
    /// the linear momentum `m (v + ω × c)`.
    pub fn apply(&self, m: &Motion<T>) -> Force<T> {
        Force {
            ang: self.rot * m.ang + self.h.cross(&m.lin),
            lin: m.lin * self.mass - self.h.cross(&m.ang),
        }
    }

    /// The 6 × 6 matrix `[[I_O, [h]×], [−[h]×, m 1]]` acting on `(ω; v)`.
    pub fn to_matrix(self) -> nalgebra::Matrix6<T> {
        let hx = self.h.cross_matrix();
        let mut out = nalgebra::Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-hx));
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        out
    }
}
