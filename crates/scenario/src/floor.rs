//! The floor the shields advance on: how far each advance falls short, per support and pass.
//!
//! A stationary Gaussian field z(j, p) with the separable correlation
//! ```text
//! corr(z(j, p), z(j + d, p + q)) = exp(−d·pitch/ℓ) · ρ_p^|q|
//! ```
//! drawn as an AR(1) along the face inside an AR(1) over the passes (both exact for an
//! exponential correlation on a grid). An advance falls short by
//! ```text
//! δ(j, p) = max(0, μ + σ z(j, p))        outside a zone,
//! δ(j, p) + s_zone                        in a soft zone (the shield sinks and ploughs),
//! δ(j, p) (1 − w_j)                        in a hard zone,
//! ```
//! where a soft zone adds s_zone·w_j and w_j is 1 inside the zone and falls off as a raised
//! cosine over one correlation length outside it, w = ½(1 + cos(π d/ℓ)) at a distance d < ℓ:
//! a zone's edge is no sharper than the field itself (a step of s_zone from one pan to the
//! next would bend the chain by s_zone/L on every pass). A soft floor, a step and binding all
//! enter as this one number: the stroke the pull leaves
//! when the shield stops (docs/shears.md). Seeded; the same seed gives the same floor.

use hydraulics::Rng;

use crate::config::{FloorConfig, FloorKind, ValidConfig};

/// δ(j, p) of every support and pass, m.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorField {
    /// [pass][support].
    shortfalls_m: Vec<Vec<f64>>,
}

impl FloorField {
    /// The field of `supports` at `pitch_m` over `passes`, from the run's floor stream.
    pub fn new(floor: &FloorConfig, supports: usize, pitch_m: f64, passes: u32, rng: Rng) -> Self {
        let mut rng = rng;
        let along = (-pitch_m / floor.correlation_length_m).exp();
        let across = floor.pass_correlation;
        let mut z = vec![0.0; supports];
        let mut shortfalls_m = Vec::with_capacity(passes as usize);
        for p in 0..passes {
            let mut e = 0.0;
            for (j, zj) in z.iter_mut().enumerate() {
                let g = rng.gaussian();
                e = if j == 0 {
                    g
                } else {
                    along * e + (1.0 - along * along).sqrt() * g
                };
                *zj = if p == 0 {
                    e
                } else {
                    across * *zj + (1.0 - across * across).sqrt() * e
                };
            }
            shortfalls_m.push(
                z.iter()
                    .enumerate()
                    .map(|(j, zj)| shortfall_m(floor, j, pitch_m, *zj))
                    .collect(),
            );
        }
        Self { shortfalls_m }
    }

    /// The run's floor (None without `[advance]` or a shearer).
    pub fn of(config: &ValidConfig) -> Option<Self> {
        let advance = config.advance.as_ref()?;
        let plan = config.shearer()?;
        Some(Self::new(
            &advance.floor,
            config.face.supports,
            plan.pitch_m,
            plan.passes,
            config.floor_rng(),
        ))
    }

    /// δ(j, p), m (0 beyond the field).
    pub fn shortfall_m(&self, support: usize, pass: u32) -> f64 {
        self.shortfalls_m
            .get(pass as usize)
            .and_then(|row| row.get(support))
            .copied()
            .unwrap_or(0.0)
    }
}

fn shortfall_m(floor: &FloorConfig, support: usize, pitch_m: f64, z: f64) -> f64 {
    let mut shortfall = (floor.shortfall_mean_m + floor.shortfall_sigma_m * z).max(0.0);
    for zone in &floor.zones {
        let [from, to] = zone.supports;
        let d = (from.saturating_sub(support) + support.saturating_sub(to)) as f64 * pitch_m;
        let w = if d <= 0.0 {
            1.0
        } else if d < floor.correlation_length_m {
            0.5 * (1.0 + (std::f64::consts::PI * d / floor.correlation_length_m).cos())
        } else {
            0.0
        };
        shortfall = match zone.kind {
            FloorKind::Soft => shortfall + zone.shortfall_m * w,
            FloorKind::Hard => shortfall * (1.0 - w),
        };
    }
    shortfall
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FloorZone;

    fn field(floor: &FloorConfig, n: usize, passes: u32) -> FloorField {
        FloorField::new(floor, n, 1.75, passes, Rng::for_stream(3, 9))
    }

    /// Neighbours a pitch apart are correlated as exp(−pitch/ℓ), far ones hardly at all, and
    /// the same seed gives the same floor.
    #[test]
    fn the_field_is_correlated_along_the_face_as_configured() {
        let floor = FloorConfig {
            shortfall_mean_m: 0.0,
            shortfall_sigma_m: 1.0,
            correlation_length_m: 10.0,
            pass_correlation: 0.0,
            zones: Vec::new(),
        };
        // Without the clamp at 0 the field is z itself: read it through a large mean.
        let shifted = FloorConfig {
            shortfall_mean_m: 100.0,
            ..floor.clone()
        };
        let f = field(&shifted, 4000, 1);
        let z: Vec<f64> = (0..4000).map(|j| f.shortfall_m(j, 0) - 100.0).collect();
        let corr = |lag: usize| {
            let pairs = z.len() - lag;
            (0..pairs).map(|j| z[j] * z[j + lag]).sum::<f64>() / pairs as f64
        };
        let expected = (-1.75f64 / 10.0).exp();
        assert!((corr(0) - 1.0).abs() < 0.1, "variance {}", corr(0));
        assert!((corr(1) - expected).abs() < 0.06, "lag 1: {}", corr(1));
        assert!(corr(40).abs() < 0.15, "lag 40: {}", corr(40));
        assert_eq!(field(&shifted, 50, 2), field(&shifted, 50, 2));
        assert!(
            (0..50).all(|j| field(&floor, 50, 1).shortfall_m(j, 0) >= 0.0),
            "an advance never overshoots"
        );
    }

    /// A soft zone adds its shortfall on every pass; a hard one takes all of it away.
    #[test]
    fn zones_make_the_floor_softer_or_harder() {
        let floor = FloorConfig {
            zones: vec![
                FloorZone {
                    supports: [2, 4],
                    kind: FloorKind::Soft,
                    shortfall_m: 0.02,
                },
                FloorZone {
                    supports: [12, 13],
                    kind: FloorKind::Hard,
                    shortfall_m: 0.0,
                },
            ],
            ..FloorConfig::default()
        };
        let plain = field(
            &FloorConfig {
                zones: Vec::new(),
                ..floor.clone()
            },
            30,
            3,
        );
        let zoned = field(&floor, 30, 3);
        for p in 0..3 {
            for j in 2..=4 {
                let extra = zoned.shortfall_m(j, p) - plain.shortfall_m(j, p);
                assert!((extra - 0.02).abs() < 1e-12);
            }
            assert_eq!(zoned.shortfall_m(12, p), 0.0);
            // One pan off the zone's edge (1.75 m of a 10 m correlation length): most of it.
            let edge = zoned.shortfall_m(1, p) - plain.shortfall_m(1, p);
            let w = 0.5 * (1.0 + (std::f64::consts::PI * 0.175).cos());
            assert!((edge - 0.02 * w).abs() < 1e-12, "{edge}");
            assert_eq!(
                zoned.shortfall_m(25, p),
                plain.shortfall_m(25, p),
                "far away"
            );
        }
    }
}
