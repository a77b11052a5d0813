//! The vehicle linearised about straight running, and the linear bicycle
//! model it is checked against.
//!
//! The operating point is [`Vehicle::static_state`]: forward speed U, wheels
//! rolling at U / Rw, springs and tyres at their static compressions, all
//! inputs zero. It is an equilibrium of every energy state (the model has no
//! rolling resistance or aerodynamic drag); only the trajectory position x
//! grows at U.

use bondsim_engine::{LinearModel, LinearizeError};
use nalgebra::{Complex, Matrix2};

use crate::corner::Corner;
use crate::vehicle::Vehicle;

impl Vehicle {
    /// The straight-running operating point at `speed` (m/s): the states of
    /// [`static_state`](Self::static_state) and zero inputs.
    pub fn straight_running(&self, speed: f64) -> (Vec<f64>, Vec<f64>) {
        (
            self.static_state(speed),
            vec![0.0; self.model().inputs().len()],
        )
    }

    /// The model linearised about straight running at `speed` (m/s); see
    /// [`bondsim_engine::Model::linearize`].
    ///
    /// ```
    /// use bondsim_vehicle::{Vehicle, params::VehicleParams};
    /// let car = Vehicle::new(VehicleParams::default()).unwrap();
    /// let lin = car.linearize_straight(12.5).unwrap();
    /// assert_eq!(lin.a.nrows(), car.model().state_count());
    /// ```
    pub fn linearize_straight(&self, speed: f64) -> Result<LinearModel, LinearizeError> {
        let (x, u) = self.straight_running(speed);
        self.model().linearize(0.0, &x, &u)
    }
}

/// The linear two-degree-of-freedom bicycle model (lateral velocity v and
/// yaw rate r) at constant forward speed U:
///
/// ```text
/// m v' = -(Cf + Cr)/U v - (a Cf - b Cr)/U r - m U r
/// Iz r' = -(a Cf - b Cr)/U v - (a^2 Cf + b^2 Cr)/U r
/// ```
///
/// with Cf, Cr the axle cornering stiffnesses (N/rad), a, b the distances
/// of the front and rear axles from the centre of mass (m), m the mass (kg)
/// and Iz the yaw moment of inertia (kg m^2).
#[derive(Clone, Debug, PartialEq)]
pub struct BicycleModel {
    /// Mass, kg: the vehicle's body mass (the mass that moves laterally in
    /// the four-wheel model; the unsprung masses move only vertically).
    pub mass: f64,
    /// Yaw moment of inertia, kg m^2.
    pub yaw_inertia: f64,
    /// Centre of mass to front axle, m.
    pub a: f64,
    /// Centre of mass to rear axle, m.
    pub b: f64,
    /// Front axle cornering stiffness, N/rad.
    pub front_cornering_stiffness: f64,
    /// Rear axle cornering stiffness, N/rad.
    pub rear_cornering_stiffness: f64,
    /// Forward speed U, m/s (> 0).
    pub speed: f64,
}

impl BicycleModel {
    /// The bicycle model of `car` at an operating point linearised in `lin`:
    /// each axle's cornering stiffness is the sum over its two tyres of the
    /// small-slip lateral slope C_alpha N / N0 that all three tyre laws
    /// share, with the normal loads N read from the operating point's
    /// outputs `normal_force_*`, and the speed from the output `u`. Returns
    /// `None` when the outputs are missing or the speed is not positive.
    pub fn from_linearisation(car: &Vehicle, lin: &LinearModel) -> Option<BicycleModel> {
        let p = car.params();
        let out = |name: &str| car.model().output_index(name).map(|k| lin.y0[k]);
        let c_alpha = p.cornering_stiffness_per_wheel();
        let mut cf = 0.0;
        let mut cr = 0.0;
        for c in Corner::ALL {
            let n = out(&format!("normal_force_{}", c.tag()))?;
            if c.is_front() {
                cf += c_alpha * n / p.nominal_load_front();
            } else {
                cr += c_alpha * n / p.nominal_load_rear();
            }
        }
        let speed = out("u")?;
        if speed <= 0.0 || !speed.is_finite() {
            return None;
        }
        Some(BicycleModel {
            mass: p.body.mass,
            yaw_inertia: p.body.yaw_inertia,
            a: p.body.cg_to_front_axle,
            b: p.body.cg_to_rear_axle,
            front_cornering_stiffness: cf,
            rear_cornering_stiffness: cr,
            speed,
        })
    }

    /// The state matrix for (v, r).
    pub fn matrix(&self) -> Matrix2<f64> {
        let (m, iz, a, b, cf, cr, u) = (
            self.mass,
            self.yaw_inertia,
            self.a,
            self.b,
            self.front_cornering_stiffness,
            self.rear_cornering_stiffness,
            self.speed,
        );
        Matrix2::new(
            -(cf + cr) / (m * u),
            -(a * cf - b * cr) / (m * u) - u,
            -(a * cf - b * cr) / (iz * u),
            -(a * a * cf + b * b * cr) / (iz * u),
        )
    }

    /// The two eigenvalues in closed form, lambda = tr/2 +- sqrt(tr^2/4 -
    /// det), 1/s; the one with the smaller real part (or negative imaginary
    /// part) first.
    pub fn eigenvalues(&self) -> [Complex<f64>; 2] {
        let a = self.matrix();
        let tr = a[(0, 0)] + a[(1, 1)];
        let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
        let disc = Complex::new(tr * tr / 4.0 - det, 0.0).sqrt();
        let half = Complex::new(tr / 2.0, 0.0);
        let (l1, l2) = (half - disc, half + disc);
        [l1, l2]
    }

    /// The understeer gradient K = m (b Cr - a Cf) / (L Cf Cr), rad s^2/m
    /// (positive: understeer).
    pub fn understeer_gradient(&self) -> f64 {
        let l = self.a + self.b;
        self.mass
            * (self.b * self.rear_cornering_stiffness - self.a * self.front_cornering_stiffness)
            / (l * self.front_cornering_stiffness * self.rear_cornering_stiffness)
    }
}
