//! Fuel and tank (MODEL.md §10): lower heating value, density, tank volume,
//! well-to-wheel GHG factor. Fuel energy Wh/km = m_f·H_l/3600/km; WTW GHG
//! g/km = Wh/km × factor per kWh / 1000; mpg (US) = distance in miles / fuel
//! in US gallons.

use serde::{Deserialize, Serialize};

use crate::error::{require_non_negative, require_positive, Result};
use crate::units::mpg_from_l_per_100km;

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
        require_non_negative("fuel.wtw_ghg_g_per_kwh", self.wtw_ghg_g_per_kwh)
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
