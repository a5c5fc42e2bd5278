//! Fuel and tank (docs/model.md §10): lower heating value, density, tank volume,
//! well-to-wheel GHG factor, tailpipe CO2 per kg. Fuel energy Wh/km =
//! m_f·H_l/3600/km; WTW GHG g/km = Wh/km × factor per kWh / 1000; mpg (US) =
//! distance in miles / fuel in US gallons; tailpipe CO2 g/km = fuel kg/km ×
//! CO2 per kg (all the fuel's carbon burnt to CO2, the carbon balance type
//! approval uses).

use serde::{Deserialize, Serialize};

use crate::error::{require_non_negative, require_positive, Result};
use crate::units::{mpg_from_l_per_100km, J_PER_WH};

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
    /// Tailpipe CO2 per kg of fuel burnt, g/kg (its carbon mass fraction ×
    /// 44.009/12.011).
    pub co2_g_per_kg: f64,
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
            co2_g_per_kg: E10_CO2_G_PER_KG,
            fuel_in_test_mass: true,
        }
    }
}

/// Tailpipe CO2 of E10 petrol, g per kg: the WLTP E10 reference fuel
/// C H1.93 O0.033 (UN GTR No. 15; Regulation (EU) 2017/1151, whose E10
/// fuel-consumption formula 0.1206/D·(0.829·HC + 0.429·CO + 0.273·CO2) uses
/// the same carbon share) is 12.011/(12.011 + 1.93·1.008 + 0.033·15.999) =
/// 0.82924 carbon by mass, which burns to 0.82924 × 44.009/12.011 kg CO2.
pub const E10_CO2_G_PER_KG: f64 = 3038.4;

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
        require_non_negative("fuel.wtw_ghg_g_per_kwh", self.wtw_ghg_g_per_kwh)?;
        require_non_negative("fuel.co2_g_per_kg", self.co2_g_per_kg)
    }

    /// Fuel energy per kg, J/kg.
    pub fn j_per_kg(&self) -> f64 {
        self.lhv_mj_per_kg * 1e6
    }

    /// Fuel volume per distance of a fuel energy per distance, L/100 km.
    pub fn l_per_100km(&self, fuel_wh_per_km: f64) -> f64 {
        100.0 * fuel_wh_per_km * J_PER_WH / self.j_per_kg() / self.density_kg_per_l
    }

    /// Tailpipe CO2 of a fuel energy per distance, g/km.
    pub fn co2_g_per_km(&self, fuel_wh_per_km: f64) -> f64 {
        fuel_wh_per_km * J_PER_WH / self.j_per_kg() * self.co2_g_per_kg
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
        assert!((fuel.l_per_100km(u.fuel_wh_per_km) - 10.0).abs() < 1e-12);
        // 0.1 L/km of 0.746 kg/L at 3038.4 g/kg.
        let co2 = fuel.co2_g_per_km(u.fuel_wh_per_km);
        assert!((co2 - 0.1 * 0.746 * 3038.4).abs() < 1e-9, "{co2}");
    }

    #[test]
    fn e10_co2_follows_from_the_reference_fuel_formula() {
        let (c, h, o): (f64, f64, f64) = (12.011, 1.008, 15.999);
        let carbon_share = c / (c + 1.93 * h + 0.033 * o);
        assert!((carbon_share - 0.829).abs() < 5e-4, "{carbon_share}");
        let co2 = carbon_share * (c + 2.0 * o) / c * 1000.0;
        assert!((co2 - E10_CO2_G_PER_KG).abs() < 0.05, "{co2}");
    }
}
