//! Unit conversion constants.
//!
//! Everything inside the crate is SI (m, s, kg, N, W, J, rad/s, Pa, m³; A, V and
//! Ah only at the battery interface). Conversions to km/h, mph, rpm, L, gal,
//! kWh and Wh/km happen only at the edges (file parsing, reports). Every `f64`
//! whose unit is not SI-obvious carries its unit in its name (`speed_mps`,
//! `energy_wh_per_km`, `displacement_m3`).

/// Metres per second in one mile per hour (exact).
pub const MPS_PER_MPH: f64 = 0.44704;
/// Metres per second in one kilometre per hour.
pub const MPS_PER_KPH: f64 = 1.0 / 3.6;
/// Metres in one statute mile (exact).
pub const M_PER_MILE: f64 = 1609.344;
/// Litres in one US gallon (exact).
pub const L_PER_US_GALLON: f64 = 3.785411784;
/// Electricity counted as one gallon of gasoline in the EPA's MPGe, kWh
/// (33.705 kWh per gallon, the EPA fuel-economy label's convention; often
/// rounded to 33.7).
pub const KWH_PER_GGE: f64 = 33.705;
/// Joules in one watt-hour.
pub const J_PER_WH: f64 = 3600.0;
/// Joules in one kilowatt-hour.
pub const J_PER_KWH: f64 = 3.6e6;
/// Pascals in one bar.
pub const PA_PER_BAR: f64 = 1.0e5;
/// Cubic metres in one litre.
pub const M3_PER_L: f64 = 1.0e-3;
/// Rad/s in one revolution per minute.
pub const RADPS_PER_RPM: f64 = std::f64::consts::PI / 30.0;
/// Newtons in one pound-force (exact).
pub const N_PER_LBF: f64 = 4.448_221_615_260_5;
/// Coulombs in one ampere-hour.
pub const C_PER_AH: f64 = 3600.0;

/// `speed_rpm` rounded to 1e-6 rpm, so that a speed converted from rad/s
/// prints as 750 rather than 750.0000000000001.
pub fn round_rpm(speed_rpm: f64) -> f64 {
    (speed_rpm * 1e6).round() / 1e6
}

/// A speed in rad/s as rpm, rounded by [`round_rpm`].
pub fn rpm_of(speed_radps: f64) -> f64 {
    round_rpm(speed_radps / RADPS_PER_RPM)
}

/// Converts an energy in joules over a distance in metres to Wh/km.
pub fn wh_per_km(energy_j: f64, distance_m: f64) -> f64 {
    (energy_j / J_PER_WH) / (distance_m / 1000.0)
}

/// US miles per gallon of a consumption in L/100 km.
pub fn mpg_from_l_per_100km(l_per_100km: f64) -> f64 {
    (100_000.0 / M_PER_MILE) / (l_per_100km / L_PER_US_GALLON)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpm_converted_back_from_rad_per_s_is_clean() {
        let speed = 750.0 * RADPS_PER_RPM;
        assert_ne!(speed / RADPS_PER_RPM, 750.0);
        assert_eq!(rpm_of(speed), 750.0);
        assert_eq!(round_rpm(3_628.310_123_4), 3_628.310_123);
    }

    #[test]
    fn sixty_mph_in_mps() {
        assert!((60.0 * MPS_PER_MPH - 26.8224).abs() < 1e-12);
    }

    #[test]
    fn mpg_of_the_golden_hrv_consumption() {
        assert!((mpg_from_l_per_100km(11.1465) - 21.1021).abs() < 1e-3);
    }

    #[test]
    fn wh_per_km_of_one_kwh_over_ten_km() {
        assert!((wh_per_km(J_PER_KWH, 10_000.0) - 100.0).abs() < 1e-12);
    }
}
