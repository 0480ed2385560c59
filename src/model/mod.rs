//! What is solved: the case, the physics parameters, the closures and the boundary fluxes.

pub mod boundary;
pub mod case;
pub mod closure;
pub mod regularization;

pub use regularization::Regularization;

use closure::Closure;
use serde::{Deserialize, Serialize};

/// How the inelastic losses depend on a restitution coefficient e: the energy a collision
/// takes away is (1 - e^2) / 2 of its normal relative kinetic energy, which the paper's
/// closures and boundary fluxes write as (1 - e), its nearly elastic form
/// (docs/model.md#exact-losses).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Losses {
    /// The paper's: (1 - e) in the base flux, the sidewall loss and Jenkins' cooling.
    #[default]
    NearlyElastic,
    /// Frictionless spheres' exact factor: each of the three times (1 + e) / 2.
    Exact,
}

impl Losses {
    pub fn name(self) -> &'static str {
        match self {
            Losses::NearlyElastic => "nearly-elastic",
            Losses::Exact => "exact",
        }
    }

    /// The factor that takes a nearly elastic loss to this one, at restitution `e`:
    /// 1, or (1 + e) / 2.
    pub fn factor(self, e: f64) -> f64 {
        match self {
            Losses::NearlyElastic => 1.0,
            Losses::Exact => 0.5 * (1.0 + e),
        }
    }
}

/// The density of sphere centres in contact with the base and the sidewall, which sets the
/// rate of the walls' collisions and so the base's input and the sidewall's loss
/// (docs/model.md#wall-contact).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallContact {
    /// The paper's: n g0, Enskog's contact value between two spheres.
    #[default]
    Enskog,
    /// The contact theorem of hard spheres at a hard flat wall: n (1 + 4 eta g0), which is
    /// p / T of the elastic gas.
    ContactTheorem,
}

impl WallContact {
    pub fn name(self) -> &'static str {
        match self {
            WallContact::Enskog => "enskog",
            WallContact::ContactTheorem => "contact-theorem",
        }
    }

    /// The density at contact with a wall of a gas of density `n` next to it.
    #[inline]
    pub fn density<S: crate::scalar::Real>(self, n: S) -> S {
        let eta = closure::packing(n);
        let g0 = closure::contact_value(eta);
        match self {
            WallContact::Enskog => n * g0,
            WallContact::ContactTheorem => n * (eta * g0 * 4.0 + 1.0),
        }
    }
}

/// The parameters of the physics, dimensionless.
#[derive(Clone, Debug)]
pub struct Physics {
    pub closure: Closure,
    /// Particle-particle restitution e.
    pub restitution: f64,
    /// Base restitution eb.
    pub restitution_base: f64,
    /// Sidewall restitution ew.
    pub restitution_wall: f64,
    /// Root-mean-square base velocity Vb*.
    pub vb: f64,
    /// Prefactor F of the boundary energy fluxes (1 = kinetic theory, 2 = paper's text).
    pub flux_factor: f64,
    /// The number of particles N: with the grid's radius and height, the bed's mean
    /// density, the scale of the near-vacuum regularization.
    pub particles: f64,
    /// L of the rarefied-gas limit of the viscosities, in particle diameters
    /// (docs/model.md#rarefied-viscosity): mu and lambda carry 1 / (1 + lambda_mfp / L).
    /// None: the paper's closures as they are.
    pub mean_free_path_limit: Option<f64>,
    /// Nearly elastic (the paper's) or exact inelastic losses (docs/model.md#exact-losses).
    pub losses: Losses,
    /// The contact density of the walls' collisions (docs/model.md#wall-contact).
    pub wall_contact: WallContact,
    /// L_z of the limit of vertical conduction, in particle diameters
    /// (docs/model.md#vertical-conduction): the heat flux through horizontal faces carries
    /// 1 / (1 + lambda_mfp / L_z). None: the closures' conduction as it is.
    pub vertical_conduction_limit: Option<f64>,
}

impl Physics {
    /// F of the base flux (2.40), times (1 + eb) / 2 with exact losses.
    pub fn base_flux_factor(&self) -> f64 {
        self.flux_factor * self.losses.factor(self.restitution_base)
    }

    /// F of the sidewall loss (2.43), times (1 + ew) / 2 with exact losses.
    pub fn wall_flux_factor(&self) -> f64 {
        self.flux_factor * self.losses.factor(self.restitution_wall)
    }

    /// The factor on the closure's collisional cooling: (1 + e) / 2 for Jenkins' (2.11)
    /// with exact losses; 1 otherwise (Garzo-Dufty's cooling already carries 1 - e^2).
    pub fn jenkins_cooling_factor(&self) -> f64 {
        self.losses.factor(self.restitution)
    }

    /// The closure's transport at one point, with the cooling of [`Physics::losses`] (not
    /// yet the rarefied-viscosity limit, which `Model::transport` takes at the inertial
    /// density).
    pub fn closure_transport<S: crate::scalar::Real>(
        &self,
        n: S,
        temperature: S,
    ) -> closure::Transport<S> {
        let tr = self.closure.transport(n, temperature, self.restitution);
        match self.closure {
            Closure::Jenkins => tr.with_cooling_factor(self.jenkins_cooling_factor()),
            Closure::GarzoDufty => tr,
        }
    }
}

/// A lossy-wall Jenkins bed for unit tests.
#[cfg(test)]
impl Physics {
    pub(crate) fn for_tests() -> Self {
        Physics {
            closure: Closure::Jenkins,
            restitution: 0.9,
            restitution_base: 0.9,
            restitution_wall: 0.7,
            vb: 1.2,
            flux_factor: 1.0,
            particles: 700.0,
            mean_free_path_limit: None,
            losses: Losses::NearlyElastic,
            wall_contact: WallContact::Enskog,
            vertical_conduction_limit: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::boundary::{base_flux_in, wall_flux_in};
    use super::*;
    use std::f64::consts::PI;

    /// The energy a frictionless sphere brings a flat wall of restitution `e` moving with
    /// velocity w, integrated over a Maxwellian of temperature `t` (normal velocity v) and a
    /// Gaussian wall velocity of mean square `w2` (none at w2 = 0): per unit area and
    /// unit n g0, the rate (w - v) times the energy gain (1 + e) w g - (1 - e^2) g^2 / 2 of
    /// a collision at closing speed g = w - v > 0. A direct quadrature, independent of
    /// the closed forms.
    fn collision_integral(t: f64, w2: f64, e: f64) -> f64 {
        let gauss = |x: f64, var: f64| (-x * x / (2.0 * var)).exp() / (2.0 * PI * var).sqrt();
        let gain = |v: f64, w: f64| {
            let g = w - v;
            if g <= 0.0 {
                0.0
            } else {
                g * ((1.0 + e) * w * g - 0.5 * (1.0 - e * e) * g * g)
            }
        };
        let (m, sv) = (4000, t.sqrt() * 10.0);
        let h = 2.0 * sv / m as f64;
        let vs = (0..=m).map(|k| -sv + k as f64 * h);
        if w2 == 0.0 {
            return vs.map(|v| gauss(v, t) * gain(v, 0.0) * h).sum();
        }
        let sw = w2.sqrt() * 10.0;
        let hw = 2.0 * sw / m as f64;
        vs.map(|v| {
            let inner: f64 = (0..=m)
                .map(|k| -sw + k as f64 * hw)
                .map(|w| gauss(w, w2) * gain(v, w) * hw)
                .sum();
            gauss(v, t) * inner * h
        })
        .sum()
    }

    /// With exact losses the base flux and the sidewall loss are the collision integral
    /// for frictionless spheres; the paper's nearly elastic forms are not (by (1 + e) / 2).
    #[test]
    fn exact_boundary_fluxes_are_the_collision_integral() {
        let n = 1e-9; // dilute: g0 = 1
        for (t, vb, e) in [(4.0, 1.14, 0.91), (2.0, 1.54, 0.5), (6.0, 0.8, 0.68)] {
            let p = Physics {
                restitution_base: e,
                restitution_wall: e,
                vb,
                losses: Losses::Exact,
                ..Physics::for_tests()
            };
            let base = base_flux_in(n, t, vb, e, p.base_flux_factor(), p.wall_contact) / n;
            let want = collision_integral(t, vb * vb, e);
            assert!((base / want - 1.0).abs() < 1e-6, "base {base} {want}");
            let wall = wall_flux_in(n, t, e, p.wall_flux_factor(), p.wall_contact) / n;
            let want = collision_integral(t, 0.0, e);
            assert!((wall / want - 1.0).abs() < 1e-6, "wall {wall} {want}");
            let paper = Physics {
                losses: Losses::NearlyElastic,
                ..p
            };
            let wall = wall_flux_in(n, t, e, paper.wall_flux_factor(), paper.wall_contact) / n;
            assert!((wall / want - 2.0 / (1.0 + e)).abs() < 1e-6);
        }
    }

    /// Exact losses give Jenkins' cooling Haff's dilute rate for frictionless spheres,
    /// 2 sqrt(pi) (1 - e^2) n^2 T^(3/2); Garzo-Dufty's is left as it is.
    #[test]
    fn exact_jenkins_cooling_is_haffs_dilute_rate() {
        let (n, t) = (1e-7, 3.0);
        for e in [0.91, 0.5] {
            let p = Physics {
                restitution: e,
                losses: Losses::Exact,
                ..Physics::for_tests()
            };
            let gamma = p.closure_transport(n, t).gamma;
            let haff = 2.0 * PI.sqrt() * (1.0 - e * e) * n * n * t.powf(1.5);
            assert!((gamma / haff - 1.0).abs() < 1e-5, "{gamma} {haff}");
            let paper = Physics {
                losses: Losses::NearlyElastic,
                ..p.clone()
            };
            let ratio = paper.closure_transport(n, t).gamma / gamma;
            assert!((ratio - 2.0 / (1.0 + e)).abs() < 1e-12);
            let gd = |l| {
                Physics {
                    closure: Closure::GarzoDufty,
                    losses: l,
                    ..p.clone()
                }
                .closure_transport(n, t)
                .gamma
            };
            assert_eq!(gd(Losses::Exact), gd(Losses::NearlyElastic));
        }
    }

    /// Without the key the model's coefficients and fluxes are the paper's, bit for bit.
    #[test]
    fn nearly_elastic_losses_are_the_papers() {
        let p = Physics::for_tests();
        assert_eq!(p.losses, Losses::NearlyElastic);
        assert_eq!(p.base_flux_factor(), p.flux_factor);
        assert_eq!(p.wall_flux_factor(), p.flux_factor);
        let (a, b) = (
            p.closure_transport(0.2, 3.0),
            p.closure.transport(0.2, 3.0, p.restitution),
        );
        assert_eq!(a.gamma.to_bits(), b.gamma.to_bits());
    }
}
