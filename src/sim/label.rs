//! Label figures (docs/model.md §10): the figures a standard procedure's
//! regulation states, column by column (city, highway, combined; the WLTC
//! phases), computed from the per-distance results of the cycles, their
//! phases and their weighting.
//!
//! * EPA style, unadjusted (the label's 5-cycle or 0.7 derating is not
//!   applied): mpg = miles per US gallon of fuel; MPGe = miles per gallon
//!   equivalent with 33.705 kWh of AC (wall) electricity counted as one
//!   gallon, and a hybrid's fuel counted in gallons; a hybrid's CS mpg. A
//!   plug-in hybrid's figures are SAE J2841 UF-weighted, as everywhere.
//! * EU style (WLTP, NEDC): fuel L/100 km, tailpipe CO2 g/km from the fuel's
//!   carbon (`[fuel] co2_g_per_kg`), AC electricity kWh/100 km. A plug-in
//!   hybrid gets its charge-depleting (CD) and charge-sustaining (CS)
//!   figures separately, not the WLTP's own utility-factor weighting: its
//!   coefficients are a fit to European driving statistics that cannot be
//!   derived from first principles and were revised with Euro 6e-bis, and
//!   they were not at hand to check against the regulation text.

use serde::Serialize;

use crate::components::fuel::Fuel;
use crate::procedure::{Label, LabelSource, LabelStyle};
use crate::sim::evaluate::{CycleReport, WeightedReport};
use crate::sim::phases::PhaseReport;
use crate::units::{mpg_from_l_per_100km, KWH_PER_GGE, L_PER_US_GALLON, M_PER_MILE};

/// A procedure's label figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct LabelReport {
    /// The procedure's name.
    pub procedure: String,
    /// The figures of each label column, in order (a column without any,
    /// such as a phase of a hybrid's balanced CS result, is left out of the
    /// serialised form).
    #[serde(serialize_with = "stated_columns")]
    pub columns: Vec<(String, LabelFigures)>,
}

/// The figures of one label column (`None`: not stated for this vehicle,
/// procedure or column).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[non_exhaustive]
pub struct LabelFigures {
    /// Distance of the cycle or phase, km (none for a weighted column).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance_km: Option<f64>,
    /// EPA: fuel economy, unadjusted, US mpg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mpg_unadjusted: Option<f64>,
    /// EPA: miles per gallon equivalent, unadjusted (AC electricity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mpge_unadjusted: Option<f64>,
    /// EPA: a hybrid's charge-sustaining fuel economy, unadjusted, US mpg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cs_mpg_unadjusted: Option<f64>,
    /// EU: fuel, L/100 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fuel_l_per_100km: Option<f64>,
    /// EU: tailpipe CO2, g/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub co2_g_per_km: Option<f64>,
    /// EU: AC electricity, kWh/100 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub electricity_ac_kwh_per_100km: Option<f64>,
    /// EU: a plug-in hybrid's fuel over its CD run, L/100 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cd_fuel_l_per_100km: Option<f64>,
    /// EU: a plug-in hybrid's tailpipe CO2 over its CD run, g/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cd_co2_g_per_km: Option<f64>,
    /// EU: a plug-in hybrid's AC electricity over its CD run, kWh/100 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cd_electricity_ac_kwh_per_100km: Option<f64>,
    /// EU: a hybrid's charge-sustaining fuel, L/100 km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cs_fuel_l_per_100km: Option<f64>,
    /// EU: a hybrid's charge-sustaining tailpipe CO2, g/km.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cs_co2_g_per_km: Option<f64>,
    /// Whether the vehicle followed the cycle the column's figures come
    /// from ([`CycleReport::followed`]; a phase: its whole cycle; the
    /// weighted column: every cycle). Figures of a cycle not followed are
    /// not the label's: the vehicle drove less than the cycle asks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drivable: Option<bool>,
}

/// Serialises the columns that state any figure, as an ordered map.
fn stated_columns<S: serde::Serializer>(
    columns: &[(String, LabelFigures)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let stated: Vec<&(String, LabelFigures)> = columns
        .iter()
        .filter(|(_, f)| *f != LabelFigures::default())
        .collect();
    serializer.collect_map(stated.into_iter().map(|(name, f)| (name, f)))
}

/// What a label column's figures are computed from, per distance.
#[derive(Debug, Clone, Copy, Default)]
struct Consumption {
    distance_km: Option<f64>,
    /// Fuel (a hybrid's UF-weighted), Wh/km.
    fuel_wh_per_km: Option<f64>,
    /// AC electricity (a hybrid's UF-weighted), Wh/km.
    ac_wh_per_km: Option<f64>,
    /// A hybrid's figures.
    hybrid: Option<HybridConsumption>,
}

#[derive(Debug, Clone, Copy)]
struct HybridConsumption {
    uf_fuel_wh_per_km: f64,
    uf_ac_wh_per_km: f64,
    cs_fuel_wh_per_km: f64,
    /// CD fuel and AC electricity, Wh/km (a plug-in hybrid's CD run).
    cd: Option<(f64, f64)>,
}

impl Consumption {
    /// The figures of a one-pass powertrain (`fuel`, `ac`) or of a hybrid
    /// (its UF-weighted fuel and electricity in their place).
    fn new(
        distance_km: Option<f64>,
        fuel: Option<f64>,
        ac: Option<f64>,
        hybrid: Option<HybridConsumption>,
    ) -> Self {
        Consumption {
            distance_km,
            fuel_wh_per_km: fuel.or(hybrid.map(|h| h.uf_fuel_wh_per_km)),
            ac_wh_per_km: ac.or(hybrid.map(|h| h.uf_ac_wh_per_km)),
            hybrid,
        }
    }
}

/// The label figures of `label` from the cycle reports (in procedure
/// order) and their weighting, for a vehicle burning `fuel` and charging
/// its pack at `charger_efficiency`.
pub fn report(
    label: &Label,
    procedure: &str,
    cycles: &[(String, CycleReport)],
    weighted: Option<&WeightedReport>,
    fuel: &Fuel,
    charger_efficiency: f64,
) -> LabelReport {
    let columns = label
        .columns
        .iter()
        .map(|column| {
            let source = |i: usize| cycles.get(i).map(|(_, c)| c);
            let (consumption, drivable) = match column.source {
                LabelSource::Cycle(i) => (
                    source(i).map(|c| of_cycle(c, charger_efficiency)),
                    source(i).is_some_and(CycleReport::followed),
                ),
                LabelSource::Phase { cycle, phase } => (
                    source(cycle)
                        .and_then(|c| c.phases.get(phase))
                        .map(|(_, p)| of_phase(p)),
                    source(cycle).is_some_and(CycleReport::followed),
                ),
                LabelSource::Weighted => (
                    weighted.map(of_weighted),
                    cycles.iter().all(|(_, c)| c.followed()),
                ),
            };
            let mut figures =
                consumption.map_or_else(LabelFigures::default, |c| figures(label.style, &c, fuel));
            if figures != LabelFigures::default() {
                figures.drivable = Some(drivable);
            }
            (column.label.clone(), figures)
        })
        .collect();
    LabelReport {
        procedure: procedure.to_string(),
        columns,
    }
}

fn of_cycle(c: &CycleReport, charger_efficiency: f64) -> Consumption {
    let hybrid = c.hybrid.as_ref().map(|h| HybridConsumption {
        uf_fuel_wh_per_km: h.uf_fuel_wh_per_km,
        uf_ac_wh_per_km: h.uf_electricity_ac_wh_per_km,
        cs_fuel_wh_per_km: h.cs_fuel_wh_per_km,
        cd: (h.cd_range_km > 0.0).then(|| {
            let ac = h.cd_electricity_dc_wh_per_km / charger_efficiency;
            (h.cd_fuel_wh_per_km, ac)
        }),
    });
    Consumption::new(
        Some(c.distance_km),
        c.fuel.as_ref().map(|f| f.fuel_wh_per_km),
        c.electric.as_ref().map(|e| e.electricity_ac_wh_per_km),
        hybrid,
    )
}

fn of_phase(p: &PhaseReport) -> Consumption {
    let (fuel, ac) = (p.fuel_wh_per_km, p.electricity_ac_wh_per_km);
    Consumption::new(Some(p.distance_km), fuel, ac, None)
}

fn of_weighted(w: &WeightedReport) -> Consumption {
    let hybrid = w.hybrid.as_ref().map(|h| HybridConsumption {
        uf_fuel_wh_per_km: h.uf_fuel_wh_per_km,
        uf_ac_wh_per_km: h.uf_electricity_ac_wh_per_km,
        cs_fuel_wh_per_km: h.cs_fuel_wh_per_km,
        cd: None,
    });
    Consumption::new(
        None,
        w.fuel.as_ref().map(|f| f.fuel_wh_per_km),
        w.electric.as_ref().map(|e| e.electricity_ac_wh_per_km),
        hybrid,
    )
}

fn figures(style: LabelStyle, c: &Consumption, fuel: &Fuel) -> LabelFigures {
    let base = LabelFigures {
        distance_km: c.distance_km,
        ..LabelFigures::default()
    };
    let mpg = |wh_per_km: f64| mpg_from_l_per_100km(fuel.l_per_100km(wh_per_km));
    let per_100km = |wh_per_km: f64| wh_per_km / 10.0;
    let one_pass = c.hybrid.is_none();
    match style {
        LabelStyle::Epa => LabelFigures {
            mpg_unadjusted: c.fuel_wh_per_km.filter(|_| one_pass).map(mpg),
            mpge_unadjusted: c
                .ac_wh_per_km
                .map(|ac| mpge(fuel, c.fuel_wh_per_km.unwrap_or(0.0), ac)),
            cs_mpg_unadjusted: c.hybrid.map(|h| mpg(h.cs_fuel_wh_per_km)),
            ..base
        },
        LabelStyle::Eu => {
            let cd = c.hybrid.and_then(|h| h.cd);
            LabelFigures {
                fuel_l_per_100km: c
                    .fuel_wh_per_km
                    .filter(|_| one_pass)
                    .map(|f| fuel.l_per_100km(f)),
                co2_g_per_km: c
                    .fuel_wh_per_km
                    .filter(|_| one_pass)
                    .map(|f| fuel.co2_g_per_km(f)),
                electricity_ac_kwh_per_100km: c.ac_wh_per_km.filter(|_| one_pass).map(per_100km),
                cd_fuel_l_per_100km: cd.map(|(f, _)| fuel.l_per_100km(f)),
                cd_co2_g_per_km: cd.map(|(f, _)| fuel.co2_g_per_km(f)),
                cd_electricity_ac_kwh_per_100km: cd.map(|(_, ac)| per_100km(ac)),
                cs_fuel_l_per_100km: c.hybrid.map(|h| fuel.l_per_100km(h.cs_fuel_wh_per_km)),
                cs_co2_g_per_km: c.hybrid.map(|h| fuel.co2_g_per_km(h.cs_fuel_wh_per_km)),
                ..base
            }
        }
    }
}

/// Miles per gallon equivalent of `fuel_wh_per_km` of fuel (counted in
/// gallons) and `ac_wh_per_km` of AC electricity (33.705 kWh a gallon).
fn mpge(fuel: &Fuel, fuel_wh_per_km: f64, ac_wh_per_km: f64) -> f64 {
    let km_per_mile = M_PER_MILE / 1000.0;
    let gallons_per_mile = fuel.l_per_100km(fuel_wh_per_km) / 100.0 * km_per_mile / L_PER_US_GALLON;
    let kwh_per_mile = ac_wh_per_km / 1000.0 * km_per_mile;
    1.0 / (gallons_per_mile + kwh_per_mile / KWH_PER_GGE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mpge_counts_33_705_kwh_of_ac_electricity_as_a_gallon() {
        let fuel = Fuel::default();
        // 33.705 kWh per 100 mi is 100 MPGe.
        let ac_wh_per_km = 33_705.0 / 100.0 / (M_PER_MILE / 1000.0);
        assert!((mpge(&fuel, 0.0, ac_wh_per_km) - 100.0).abs() < 1e-9);
        // Fuel alone: MPGe is the mpg.
        let fuel_wh_per_km = 500.0;
        let mpg = mpg_from_l_per_100km(fuel.l_per_100km(fuel_wh_per_km));
        assert!((mpge(&fuel, fuel_wh_per_km, 0.0) - mpg).abs() < 1e-9 * mpg);
    }

    #[test]
    fn eu_figures_of_a_hybrid_keep_cd_and_cs_apart() {
        let hybrid = HybridConsumption {
            uf_fuel_wh_per_km: 200.0,
            uf_ac_wh_per_km: 100.0,
            cs_fuel_wh_per_km: 450.0,
            cd: Some((10.0, 180.0)),
        };
        let c = Consumption::new(Some(10.0), None, None, Some(hybrid));
        let fuel = Fuel::default();
        let f = figures(LabelStyle::Eu, &c, &fuel);
        assert_eq!(f.fuel_l_per_100km, None, "no UF-weighted EU figure");
        assert_eq!(f.cd_electricity_ac_kwh_per_100km, Some(18.0));
        assert_eq!(f.cs_fuel_l_per_100km, Some(fuel.l_per_100km(450.0)));
        assert_eq!(f.cd_co2_g_per_km, Some(fuel.co2_g_per_km(10.0)));
        let epa = figures(LabelStyle::Epa, &c, &fuel);
        assert_eq!(epa.mpg_unadjusted, None);
        assert_eq!(epa.mpge_unadjusted, Some(mpge(&fuel, 200.0, 100.0)));
    }
}
