//! The energy balance of a run's rows, and the judgement whether a free run's energy drift
//! says that the integration was inaccurate.
//!
//! Without torques and damping `E = T + U` is conserved, so its drift `max_t |E(t) − E(0)|`
//! is the integration error in energy. It is judged against the energy that *moves* in the
//! run, `E_move = max(max_t T, max_t U − min_t U)`, not against `E(0)`: the zero of `U` is a
//! convention (an arm released from rest where `U = 0` has `E(0) = 0`), and a shift of it
//! must not change the verdict. A drift is inaccurate when it exceeds
//! `DRIFT_TOLERANCE · E_move` and also the rounding floor `ROUNDING · max_t (T + |U|)` that
//! double precision leaves even in an exact integration (so that an arm that stays at rest
//! never warns).

use crate::simulate::Sample;

/// The fraction of the moving energy beyond which a free run's drift is inaccurate: `10⁻³`.
pub const DRIFT_TOLERANCE: f64 = 1e-3;

/// The drift, relative to the magnitude `max (T + |U|)` of the energies, that rounding alone
/// can leave: `1000 ε ≈ 2.2·10⁻¹³`.
pub const ROUNDING: f64 = 1000.0 * f64::EPSILON;

/// The energies of a run's rows as they come: `E(0)`, the drift `max |E(t) − E(0)|`, the
/// largest kinetic energy and the range of the potential energy.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyBalance {
    rows: u64,
    initial: f64,
    drift: f64,
    max_kinetic: f64,
    min_potential: f64,
    max_potential: f64,
    magnitude: f64,
}

/// An inaccurate free run's drift ([`EnergyBalance::inaccurate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drift {
    /// `max |E(t) − E(0)|`, J.
    pub drift: f64,
    /// The energy that moves, `max(max T, max U − min U)`, J.
    pub moving: f64,
}

impl EnergyBalance {
    /// Takes one row's energies.
    pub fn add<const N: usize, const D: usize>(&mut self, s: &Sample<N, D>) {
        self.add_energies(s.kinetic, s.potential, s.total);
    }

    /// Takes one state's kinetic energy `T`, potential energy `U` and total `T + U` (as a
    /// row gives them; runs that keep no rows, such as lane batches, give them directly).
    pub fn add_energies(&mut self, kinetic: f64, potential: f64, total: f64) {
        if self.rows == 0 {
            self.initial = total;
            self.min_potential = potential;
            self.max_potential = potential;
        }
        self.rows += 1;
        let d = (total - self.initial).abs();
        // NaN propagates: a NaN energy makes the drift NaN.
        if d > self.drift || d.is_nan() {
            self.drift = d;
        }
        self.max_kinetic = self.max_kinetic.max(kinetic);
        self.min_potential = self.min_potential.min(potential);
        self.max_potential = self.max_potential.max(potential);
        self.magnitude = self.magnitude.max(kinetic.abs() + potential.abs());
    }

    /// The balance of these rows.
    pub fn of<'a, const N: usize, const D: usize>(
        rows: impl IntoIterator<Item = &'a Sample<N, D>>,
    ) -> Self {
        let mut balance = EnergyBalance::default();
        for s in rows {
            balance.add(s);
        }
        balance
    }

    /// The number of rows taken.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// `E(0)`, the first row's total energy (`None` without rows).
    pub fn initial(&self) -> Option<f64> {
        (self.rows > 0).then_some(self.initial)
    }

    /// `max |E(t) − E(0)|` (0 without rows; NaN if an energy was NaN).
    pub fn drift(&self) -> f64 {
        self.drift
    }

    /// The energy that moves in the run: `max(max_t T, max_t U − min_t U)` (0 without rows).
    pub fn moving(&self) -> f64 {
        if self.rows == 0 {
            return 0.0;
        }
        self.max_kinetic
            .max(self.max_potential - self.min_potential)
    }

    /// The drift allowed: `max(DRIFT_TOLERANCE · moving, ROUNDING · max (T + |U|))`.
    pub fn allowed(&self) -> f64 {
        (DRIFT_TOLERANCE * self.moving()).max(ROUNDING * self.magnitude)
    }

    /// For a free run (no torque, no damping): the drift when it is beyond [`allowed`]
    /// (the integration is not accurate), `None` when it is within (or NaN: a NaN energy is
    /// an error of its own, reported where it arose).
    ///
    /// [`allowed`]: EnergyBalance::allowed
    pub fn inaccurate(&self) -> Option<Drift> {
        (self.drift > self.allowed()).then_some(Drift {
            drift: self.drift,
            moving: self.moving(),
        })
    }
}
