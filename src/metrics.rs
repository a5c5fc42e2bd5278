//! Energy, emissions, weighting and requirements (MODEL.md §10, §15).
//!
//! Fuel energy Wh/km = m_f·H_l/3600/km; WTW GHG g/km = Wh/km × factor per kWh
//! / 1000; mpg (US) = distance in miles / fuel in US gallons. The 4-cycle
//! weights apply to per-distance quantities; per-volume figures such as mpg
//! are derived from the weighted consumption, and a weighted range is
//! 1/Σ(w_c/range_c).

use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Result};
use crate::units::{L_PER_US_GALLON, M_PER_MILE};

/// `[fuel]`: the fuel and its tank (defaults: E10 gasoline, study values).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fuel {
    /// Lower heating value H_l, MJ/kg.
    pub lhv_mj_per_kg: f64,
    /// Density, kg/L.
    pub density_kg_per_l: f64,
    /// Tank volume, L.
    pub tank_l: f64,
    /// Well-to-wheel GHG factor, g CO2e per kWh of fuel energy.
    pub wtw_ghg_g_per_kwh: f64,
    /// Count a full tank in the test mass.
    pub fuel_in_test_mass: bool,
}

impl Default for Fuel {
    fn default() -> Self {
        Fuel {
            lhv_mj_per_kg: 41.184,
            density_kg_per_l: 0.746,
            tank_l: 37.85,
            wtw_ghg_g_per_kwh: 334.0,
            fuel_in_test_mass: true,
        }
    }
}

/// Fuel use over a distance, in report units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FuelUse {
    /// Fuel mass, kg.
    pub fuel_kg: f64,
    /// Fuel volume, L.
    pub fuel_l: f64,
    /// Fuel energy per distance, Wh/km.
    pub fuel_wh_per_km: f64,
    /// Fuel volume per distance, L/100 km.
    pub fuel_l_per_100km: f64,
    /// US miles per gallon.
    pub mpg: f64,
    /// WTW GHG of the fuel, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Distance on a full tank, km.
    pub range_km: f64,
}

impl Fuel {
    /// Checks the table's values.
    pub fn validate(&self) -> Result<()> {
        require_positive("fuel.lhv_mj_per_kg", self.lhv_mj_per_kg)?;
        require_positive("fuel.density_kg_per_l", self.density_kg_per_l)?;
        require_positive("fuel.tank_l", self.tank_l)?;
        crate::error::require_non_negative("fuel.wtw_ghg_g_per_kwh", self.wtw_ghg_g_per_kwh)
    }

    /// Mass of a full tank, kg.
    pub fn tank_mass_kg(&self) -> f64 {
        self.tank_l * self.density_kg_per_l
    }

    /// Fuel use of `fuel_j` joules of fuel energy over `distance_m`.
    pub fn use_over(&self, fuel_j: f64, distance_m: f64) -> FuelUse {
        let fuel_kg = fuel_j / (self.lhv_mj_per_kg * 1e6);
        let fuel_l = fuel_kg / self.density_kg_per_l;
        let km = distance_m / 1000.0;
        let fuel_wh_per_km = fuel_j / 3600.0 / km;
        let fuel_l_per_100km = 100.0 * fuel_l / km;
        FuelUse {
            fuel_kg,
            fuel_l,
            fuel_wh_per_km,
            fuel_l_per_100km,
            mpg: mpg_from_l_per_100km(fuel_l_per_100km),
            ghg_g_per_km: fuel_wh_per_km * self.wtw_ghg_g_per_kwh / 1000.0,
            range_km: self.tank_l / (fuel_l / km),
        }
    }
}

/// US miles per gallon of a consumption in L/100 km.
pub fn mpg_from_l_per_100km(l_per_100km: f64) -> f64 {
    (100_000.0 / M_PER_MILE) / (l_per_100km / L_PER_US_GALLON)
}

/// Σ w·x over (weight, value) pairs.
pub fn weighted_sum(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    pairs.into_iter().map(|(w, x)| w * x).sum()
}

/// The weighted range 1/Σ(w_c/range_c), km.
pub fn weighted_range(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    1.0 / pairs.into_iter().map(|(w, range)| w / range).sum::<f64>()
}

/// SAE J2841 fleet utility factor of a charge-depleting distance (MODEL.md §10).
pub fn utility_factor(distance_km: f64) -> f64 {
    const C: [f64; 6] = [10.52, -7.282, -26.37, 79.08, -77.36, 26.07];
    const NORM_MI: f64 = 399.9;
    let x = distance_km * 1000.0 / M_PER_MILE / NORM_MI;
    let (sum, _) = C.iter().fold((0.0, 1.0), |(sum, power), c| {
        (sum + c * power * x, power * x)
    });
    1.0 - (-sum).exp()
}

/// `[requirements]`: the EcoCAR targets (MODEL.md §15), each optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Requirements {
    /// 4-cycle weighted (UF-weighted for a PHEV) energy, below, Wh/km.
    pub energy_wh_per_km: f64,
    /// 4-cycle weighted WTW GHG, below, g CO2e/km.
    pub ghg_g_per_km: f64,
    /// Range, above, km.
    pub range_km: f64,
    /// Top speed, above, km/h.
    pub top_speed_kph: f64,
    /// 0–60 mph, below, s.
    pub accel_0_60_mph_s: f64,
    /// Sustained grade at GVWR, at least, %.
    pub sustained_grade_pct: f64,
    /// Speed of the sustained-grade test, mph.
    pub sustained_grade_speed_mph: f64,
    /// Duration of the sustained-grade test, min.
    pub sustained_grade_duration_min: f64,
}

impl Default for Requirements {
    fn default() -> Self {
        Requirements {
            energy_wh_per_km: 370.0,
            ghg_g_per_km: 120.0,
            range_km: 320.0,
            top_speed_kph: 135.0,
            accel_0_60_mph_s: 11.0,
            sustained_grade_pct: 3.5,
            sustained_grade_speed_mph: 60.0,
            sustained_grade_duration_min: 20.0,
        }
    }
}

/// Whether a requirement is an upper or a lower bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The value must stay below the target.
    Below,
    /// The value must exceed the target.
    Above,
    /// The value must be at least the target.
    AtLeast,
}

/// One requirement's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RequirementCheck {
    /// The value reached (`None` when it could not be reached at all).
    pub value: Option<f64>,
    /// The target.
    pub target: f64,
    /// Distance to the target on the passing side (negative: failing), in
    /// the value's unit.
    pub margin: Option<f64>,
    /// Whether the requirement is met.
    pub pass: bool,
    /// The kind of bound.
    pub bound: Bound,
}

impl RequirementCheck {
    /// Checks `value` against `target` under `bound`.
    pub fn new(value: Option<f64>, target: f64, bound: Bound) -> Self {
        let margin = value.map(|v| match bound {
            Bound::Below => target - v,
            Bound::Above | Bound::AtLeast => v - target,
        });
        let pass = match (margin, bound) {
            (Some(m), Bound::AtLeast) => m >= 0.0,
            (Some(m), _) => m > 0.0,
            (None, _) => false,
        };
        RequirementCheck {
            value,
            target,
            margin,
            pass,
            bound,
        }
    }
}

/// The names of the requirements, in report order.
pub const REQUIREMENT_NAMES: [&str; 6] = [
    "energy_wh_per_km",
    "ghg_g_per_km",
    "range_km",
    "top_speed_kph",
    "accel_0_60_mph_s",
    "sustained_grade_pct",
];

/// The values a vehicle reached, for checking against [`Requirements`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RequirementValues {
    /// Weighted energy, Wh/km.
    pub energy_wh_per_km: f64,
    /// Weighted WTW GHG, g/km.
    pub ghg_g_per_km: f64,
    /// Range, km.
    pub range_km: f64,
    /// Top speed, km/h.
    pub top_speed_kph: f64,
    /// 0–60 mph, s (`None`: never reached).
    pub accel_0_60_mph_s: Option<f64>,
    /// Sustained grade at GVWR, %.
    pub sustained_grade_pct: f64,
}

impl Requirements {
    /// Checks every requirement, in [`REQUIREMENT_NAMES`] order.
    pub fn check(&self, v: &RequirementValues) -> [(&'static str, RequirementCheck); 6] {
        let checks = [
            RequirementCheck::new(
                Some(v.energy_wh_per_km),
                self.energy_wh_per_km,
                Bound::Below,
            ),
            RequirementCheck::new(Some(v.ghg_g_per_km), self.ghg_g_per_km, Bound::Below),
            RequirementCheck::new(Some(v.range_km), self.range_km, Bound::Above),
            RequirementCheck::new(Some(v.top_speed_kph), self.top_speed_kph, Bound::Above),
            RequirementCheck::new(v.accel_0_60_mph_s, self.accel_0_60_mph_s, Bound::Below),
            RequirementCheck::new(
                Some(v.sustained_grade_pct),
                self.sustained_grade_pct,
                Bound::AtLeast,
            ),
        ];
        let mut out = [("", checks[0]); 6];
        for (slot, (name, check)) in out.iter_mut().zip(REQUIREMENT_NAMES.iter().zip(checks)) {
            *slot = (name, check);
        }
        out
    }

    /// Checks the table's values.
    pub fn validate(&self) -> Result<()> {
        require_positive(
            "requirements.sustained_grade_speed_mph",
            self.sustained_grade_speed_mph,
        )?;
        require_positive(
            "requirements.sustained_grade_duration_min",
            self.sustained_grade_duration_min,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mpg_of_the_golden_hrv_consumption() {
        assert!((mpg_from_l_per_100km(11.1465) - 21.1021).abs() < 1e-3);
    }

    #[test]
    fn fuel_use_of_one_litre_over_ten_km() {
        let fuel = Fuel::default();
        let one_litre_j = 0.746 * 41.184e6;
        let u = fuel.use_over(one_litre_j, 10_000.0);
        assert!((u.fuel_l - 1.0).abs() < 1e-12);
        assert!((u.fuel_l_per_100km - 10.0).abs() < 1e-12);
        assert!((u.range_km - 378.5).abs() < 1e-9);
        assert!((u.ghg_g_per_km - u.fuel_wh_per_km * 0.334).abs() < 1e-12);
    }

    #[test]
    fn utility_factors_match_model_md_10() {
        let km = |mi: f64| mi * M_PER_MILE / 1000.0;
        assert!((utility_factor(km(10.0)) - 0.228).abs() < 5e-4);
        assert!((utility_factor(km(40.0)) - 0.617).abs() < 5e-4);
        assert!((utility_factor(km(100.0)) - 0.865).abs() < 5e-4);
        assert!((utility_factor(52.604) - 0.5507).abs() < 5e-5);
        assert_eq!(utility_factor(0.0), 0.0);
    }

    #[test]
    fn requirement_bounds_and_margins() {
        let below = RequirementCheck::new(Some(9.0), 11.0, Bound::Below);
        assert!(below.pass && below.margin == Some(2.0));
        assert!(!RequirementCheck::new(Some(11.0), 11.0, Bound::Below).pass);
        assert!(RequirementCheck::new(Some(3.5), 3.5, Bound::AtLeast).pass);
        assert!(!RequirementCheck::new(None, 11.0, Bound::Below).pass);
    }
}
