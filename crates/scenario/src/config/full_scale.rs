//! Checks of the full-scale sections: `[valve]`, `[resistance]`, `[conveyor]`, `[supply]` and
//! `[[overrides]]`. Besides ranges they check what fixed-step RK4 needs: every new mode must
//! be slow against the substep h = dt_control / substeps (ω·h ≤ 1 keeps RK4 accurate; it is
//! stable up to 2.8).

use hydraulics::SpoolOrder;

use super::checks::{non_negative, positive};
use super::error::{ConfigError, invalid};
use super::overrides::{self, SupportDifferences};
use super::schema::Config;

/// The largest ω·h a mode may have.
const MAX_OMEGA_H: f64 = 1.0;
/// The fastest a pan is assumed to slide when checking the bristle's relaxation rate, m/s: 8
/// times the `longwall` ram's flow-limited speed (0.35 l/s over its 114 cm² annulus, 31 mm/s),
/// 28 times the fastest pan of the harshest scenario (`stalled-pair.toml` without cooperation,
/// 8.9 mm/s in its trace of every 50th tick, a pan snapping out of a locked chain).
const PAN_SPEED_BOUND_MPS: f64 = 0.25;

pub(super) fn check(c: &Config) -> Result<(), ConfigError> {
    overrides::check(&c.overrides, c.face.supports, c.resistance.is_some())?;
    // The step the plant takes: the economy's coarse step is checked like any other.
    let h = c.timing.dt_control_s / f64::from(c.plant_substeps());
    let lightest_kg = (0..c.face.supports)
        .map(|j| SupportDifferences::of(&c.overrides, j).mass_scale * c.cylinder.mass_kg)
        .fold(f64::INFINITY, f64::min);
    check_valve(c, h)?;
    check_resistance(c, h, lightest_kg)?;
    check_conveyor(c, h, lightest_kg)?;
    if let Some(s) = &c.supply {
        positive("supply.pump_flow_m3_s", s.pump_flow_m3_s)?;
        positive("supply.line_drop_pa", s.line_drop_pa)?;
        positive("supply.main_volume_m3", s.main_volume_m3)?;
        positive("supply.bulk_modulus_pa", s.bulk_modulus_pa)?;
    }
    Ok(())
}

fn too_fast(field: &str, omega_rad_s: f64, h: f64) -> ConfigError {
    invalid(
        field,
        format!(
            "gives a mode of {omega_rad_s:.0} rad/s, too fast for RK4 substeps of {h} s (ω·h = {:.2} > {MAX_OMEGA_H}); raise timing.substeps or soften it",
            omega_rad_s * h
        ),
    )
}

fn check_valve(c: &Config, h: f64) -> Result<(), ConfigError> {
    let Some(v) = &c.valve else {
        return Ok(());
    };
    if v.spool != SpoolOrder::Ideal {
        positive("valve.bandwidth_hz", v.bandwidth_hz)?;
        if v.omega_rad_s() * h > MAX_OMEGA_H {
            return Err(too_fast("valve.bandwidth_hz", v.omega_rad_s(), h));
        }
    }
    if v.spool == SpoolOrder::SecondOrder
        && !(v.damping_ratio.is_finite() && v.damping_ratio > 0.0 && v.damping_ratio <= 2.0)
    {
        return Err(invalid(
            "valve.damping_ratio",
            format!("must be in (0, 2], got {}", v.damping_ratio),
        ));
    }
    non_negative("valve.dead_band_v", v.dead_band_v)?;
    let limit = c
        .controller
        .pi
        .command_limit_v
        .min(c.controller.nnoc.command_limit_v);
    if v.dead_band_v >= limit {
        return Err(invalid(
            "valve.dead_band_v",
            format!(
                "{} V: the overlap must be smaller than the command limit ({limit} V)",
                v.dead_band_v
            ),
        ));
    }
    non_negative("valve.max_flow_m3_s", v.max_flow_m3_s)?;
    if v.is_on_off() {
        non_negative("valve.opening_delay_s", v.opening_delay_s)?;
        non_negative("valve.closing_delay_s", v.closing_delay_s)?;
        positive("valve.rated_flow_m3_s", v.rated_flow_m3_s)?;
        positive("valve.rated_pressure_drop_pa", v.rated_pressure_drop_pa)?;
        positive("valve.switch_threshold_v", v.switch_threshold_v)?;
        if v.switch_threshold_v >= limit {
            return Err(invalid(
                "valve.switch_threshold_v",
                format!(
                    "{} V: a solenoid must switch below the command limit ({limit} V)",
                    v.switch_threshold_v
                ),
            ));
        }
    } else {
        for (field, value) in [
            ("valve.opening_delay_s", v.opening_delay_s),
            ("valve.closing_delay_s", v.closing_delay_s),
            ("valve.rated_flow_m3_s", v.rated_flow_m3_s),
            ("valve.rated_pressure_drop_pa", v.rated_pressure_drop_pa),
            ("valve.switch_threshold_v", v.switch_threshold_v),
        ] {
            if value != 0.0 {
                return Err(invalid(
                    field,
                    "belongs to an on/off valve; set valve.kind = \"on-off\" or leave it out",
                ));
            }
        }
    }
    Ok(())
}

fn check_resistance(c: &Config, h: f64, lightest_kg: f64) -> Result<(), ConfigError> {
    let Some(r) = &c.resistance else {
        return Ok(());
    };
    if !(r.coulomb_n.is_finite() && r.coulomb_n > 0.0) {
        return Err(invalid(
            "resistance.coulomb_n",
            format!(
                "the sliding resistance must be a positive force, got {} N",
                r.coulomb_n
            ),
        ));
    }
    if !(r.breakaway_n.is_finite() && r.breakaway_n >= r.coulomb_n) {
        return Err(invalid(
            "resistance.breakaway_n",
            format!(
                "must be at least coulomb_n = {} N (the break-away is above the sliding level), got {}",
                r.coulomb_n, r.breakaway_n
            ),
        ));
    }
    positive("resistance.stribeck_velocity_mps", r.stribeck_velocity_mps)?;
    non_negative("resistance.viscous_n_s_per_m", r.viscous_n_s_per_m)?;
    non_negative(
        "resistance.bristle_damping_n_s_per_m",
        r.bristle_damping_n_s_per_m,
    )?;
    if !(r.presliding_m.is_finite() && (1e-6..=0.1).contains(&r.presliding_m)) {
        return Err(invalid(
            "resistance.presliding_m",
            format!("must be in [1e-6, 0.1] m, got {}", r.presliding_m),
        ));
    }
    // The stiffest bristle: the largest break-away on the face over the lightest pan.
    let strongest = (0..c.face.supports)
        .map(|j| {
            let d = SupportDifferences::of(&c.overrides, j);
            r.breakaway_n * d.push_resistance_scale + d.extra_resistance_n
        })
        .fold(0.0, f64::max);
    let presliding_omega = (strongest / r.presliding_m / lightest_kg).sqrt();
    if presliding_omega * h > MAX_OMEGA_H {
        return Err(too_fast("resistance.presliding_m", presliding_omega, h));
    }
    // Sliding, the bristle relaxes at σ0|v|/g ≤ (F_s/F_c)/presliding per m/s of pan speed
    // (an override's scale and extra, and a hard spot, only lower F_s/F_c); a pan moves far
    // slower than PAN_SPEED_BOUND_MPS, even snapping out of a locked chain.
    let relaxation = r.breakaway_n / r.coulomb_n / r.presliding_m * PAN_SPEED_BOUND_MPS;
    if relaxation * h > MAX_OMEGA_H {
        return Err(too_fast("resistance.presliding_m", relaxation, h));
    }
    let damping_rate = r.bristle_damping_n_s_per_m / lightest_kg;
    if damping_rate * h > MAX_OMEGA_H {
        return Err(too_fast(
            "resistance.bristle_damping_n_s_per_m",
            damping_rate,
            h,
        ));
    }
    for (i, spot) in r.hard_spots.iter().enumerate() {
        let field = |name: &str| format!("resistance.hard_spots[{i}].{name}");
        let [first, last] = spot.supports;
        if first > last || last >= c.face.supports {
            return Err(invalid(
                &field("supports"),
                format!(
                    "[{first}, {last}] is not a range of this face's supports (0..={}, first <= last)",
                    c.face.supports - 1
                ),
            ));
        }
        let [from, to] = spot.travel_m;
        if !(from.is_finite() && to.is_finite() && from < to) {
            return Err(invalid(
                &field("travel_m"),
                format!("[{from}, {to}] must be finite with from < to"),
            ));
        }
        positive(&field("ramp_m"), spot.ramp_m)?;
        non_negative(&field("extra_n"), spot.extra_n)?;
    }
    Ok(())
}

fn check_conveyor(c: &Config, h: f64, lightest_kg: f64) -> Result<(), ConfigError> {
    let Some(k) = &c.conveyor else {
        return Ok(());
    };
    positive("conveyor.pan_length_m", k.pan_length_m)?;
    if !(k.joint_limit_deg.is_finite() && k.joint_limit_deg > 0.0 && k.joint_limit_deg <= 10.0) {
        return Err(invalid(
            "conveyor.joint_limit_deg",
            format!(
                "a connector's free angle must be in (0, 10]° (about 1° on a real face), got {}",
                k.joint_limit_deg
            ),
        ));
    }
    positive(
        "conveyor.stop_stiffness_n_m_per_rad",
        k.stop_stiffness_n_m_per_rad,
    )?;
    non_negative(
        "conveyor.stop_damping_n_m_s_per_rad",
        k.stop_damping_n_m_s_per_rad,
    )?;
    if let Some(rated) = k.rated_connector_load_n {
        non_negative("conveyor.rated_connector_load_n", rated)?;
    }
    if let Some(share) = k.drag_share_of_rating {
        if !(share > 0.0 && share <= 1.0) {
            return Err(invalid(
                "conveyor.drag_share_of_rating",
                format!("must be a share of the rating in (0, 1], got {share}"),
            ));
        }
        if k.rated_connector_load_n.is_none() {
            return Err(invalid(
                "conveyor.drag_share_of_rating",
                "is a share of conveyor.rated_connector_load_n, which is not set",
            ));
        }
    }
    let omega = k.stiffest_mode_rad_s(lightest_kg);
    if omega * h > MAX_OMEGA_H {
        return Err(too_fast("conveyor.stop_stiffness_n_m_per_rad", omega, h));
    }
    let damping_rate =
        16.0 * k.stop_damping_n_m_s_per_rad / (k.pan_length_m * k.pan_length_m * lightest_kg);
    if damping_rate * h > MAX_OMEGA_H {
        return Err(too_fast(
            "conveyor.stop_damping_n_m_s_per_rad",
            damping_rate,
            h,
        ));
    }
    if c.coupling.is_active() {
        return Err(invalid(
            "coupling",
            "the [conveyor] pan chain replaces the dead-zone coupling: set its fields to 0",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::config::ConfigError;
    use crate::presets;

    /// The drag share is a share of a rating: in (0, 1], and only with a rating to share.
    #[test]
    fn the_drag_share_is_a_share_of_a_rating() {
        let with_share = |share: f64, rated: Option<f64>| {
            let mut c = presets::longwall();
            if let Some(k) = &mut c.conveyor {
                k.drag_share_of_rating = Some(share);
                k.rated_connector_load_n = rated;
            }
            c.validate()
        };
        assert!(with_share(0.2, Some(2e6)).is_ok());
        assert!(with_share(1.0, Some(2e6)).is_ok());
        for (share, rated) in [
            (0.0, Some(2e6)),
            (1.5, Some(2e6)),
            (f64::NAN, Some(2e6)),
            (0.2, None),
        ] {
            match with_share(share, rated) {
                Err(ConfigError::Invalid { field, .. }) => {
                    assert_eq!(field, "conveyor.drag_share_of_rating", "{share} {rated:?}")
                }
                other => panic!("{share} {rated:?}: {other:?}"),
            }
        }
    }
}
