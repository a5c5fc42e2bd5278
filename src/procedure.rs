//! Test procedures as data (docs/model.md §1, §10): the cycles a vehicle is
//! driven over, the weights that combine their per-distance results, and
//! the label figures a standard procedure reports.
//!
//! A procedure is a list of cycles (standard ones or files) with weights on
//! per-distance quantities (Wh/km, g/km, L/100 km; a per-volume figure such
//! as mpg is derived from the weighted consumption, and a weighted range is
//! 1/Σ(w_c/range_c)). A cycle may carry phases: report-only parts of its
//! one run (the WLTC's low … extra-high), so that the phases' results add
//! up, distance-weighted, to the whole cycle's. A preset may also carry a
//! [`Label`]: named columns (city, highway, combined; the phases) of the
//! figures its regulation states (`crate::metrics::LABEL_METRICS`).
//!
//! Presets ([`PRESETS`], [`Procedure::preset`]):
//!
//! * `ecocar` (the default, [`Procedure::ecocar`]): the EcoCAR 4-cycle of
//!   the EcoCAR pre-project study.
//! * `epa_combined` ([`Procedure::epa_combined`]): the US EPA city (UDDS)
//!   and highway (HWFET) tests weighted 55/45 on per-distance consumption,
//!   so the combined mpg is the 55/45 harmonic mean (40 CFR Part 600);
//!   unadjusted figures.
//! * `wltp` ([`Procedure::wltp`]): the WLTC class 3b (UN GTR No. 15) with
//!   its four phases.
//! * `nedc` ([`Procedure::nedc`]): the NEDC (UN ECE R83/R101) with its
//!   urban (ECE) and extra-urban (EUDC) parts.
//!
//! [`Procedure::prepare`] turns the cycles once into shared kinematics
//! ([`PreparedCycle`]) for a scheme and step.

use std::borrow::Cow;
use std::sync::{Arc, OnceLock};

use crate::components::{CycleForces, Glider};
use crate::cycle::{DriveCycle, StandardCycle, FOUR_CYCLE};
use crate::error::{Error, Result};
use crate::kinematics::{Kinematics, Scheme};

/// A report-only part of a procedure cycle's run: the steps that end after
/// the previous phase's end and no later than `end_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Its label in reports and metric names (`low`, `eudc`).
    pub label: String,
    /// Time of its last sample after the cycle's first, s.
    pub end_s: f64,
}

/// One cycle of a procedure, its weight and its phases.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcedureCycle {
    /// The cycle (shared; its name names the results).
    pub cycle: Arc<DriveCycle>,
    /// Weight on per-distance quantities (0: reported, not weighted).
    pub weight: f64,
    /// Phases reported from the cycle's run, in order, the last ending with
    /// the cycle (empty: none).
    pub phases: Vec<Phase>,
}

impl ProcedureCycle {
    /// `cycle` with `weight` and no phases.
    pub fn new(cycle: DriveCycle, weight: f64) -> Self {
        ProcedureCycle {
            cycle: Arc::new(cycle),
            weight,
            phases: Vec::new(),
        }
    }

    /// A standard cycle with `weight` and its standard phases (if any).
    pub fn standard(cycle: StandardCycle, weight: f64) -> Self {
        let samples = cycle.shared();
        let t = samples.time_s();
        let phases = cycle
            .phases()
            .iter()
            .map(|p| Phase {
                label: p.label.to_string(),
                end_s: t[p.last] - t[0],
            })
            .collect();
        ProcedureCycle {
            cycle: samples,
            weight,
            phases,
        }
    }
}

/// Which figures a procedure's label states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelStyle {
    /// US EPA fuel economy, unadjusted (no 5-cycle or 0.7 derating): mpg,
    /// MPGe (33.705 kWh of AC electricity per gallon), a hybrid's CS mpg.
    Epa,
    /// UN/EU type approval (WLTP, NEDC): fuel L/100 km, tailpipe CO2 g/km
    /// from the fuel's carbon, AC electricity kWh/100 km; a plug-in hybrid's
    /// charge-depleting and charge-sustaining figures separately.
    Eu,
}

/// Where a label column's figures come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelSource {
    /// The results of the procedure's cycle at this index.
    Cycle(usize),
    /// A phase of one of the procedure's cycles (by index).
    Phase {
        /// The cycle.
        cycle: usize,
        /// Its phase.
        phase: usize,
    },
    /// The procedure's weighted results.
    Weighted,
}

/// One column of a label: its name and where its figures come from.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelColumn {
    /// The column's label, used in metric names (`city`, `low`, `combined`).
    pub label: String,
    /// Its results.
    pub source: LabelSource,
}

/// The figures a standard procedure reports, column by column.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// Which figures.
    pub style: LabelStyle,
    /// The columns, in report order.
    pub columns: Vec<LabelColumn>,
}

/// A test procedure: cycles with weights, and possibly a label.
#[derive(Debug, Clone, PartialEq)]
pub struct Procedure {
    /// Its name (a preset's, or `custom` for a list written in a file).
    pub name: String,
    /// The cycles, in report order.
    pub cycles: Vec<ProcedureCycle>,
    /// The cycle whose per-cycle ranges (electric and charge-depleting) a
    /// sweep reports as columns.
    pub range_cycle: String,
    /// The label figures it reports (presets other than `ecocar`).
    pub label: Option<Label>,
}

/// Names of the procedure presets.
pub const PRESETS: [&str; 4] = ["ecocar", "epa_combined", "wltp", "nedc"];

/// The EPA's city and highway shares of the combined fuel economy.
pub const EPA_CITY_HIGHWAY_WEIGHTS: [f64; 2] = [0.55, 0.45];

/// The label of a label's whole-procedure column.
pub const COMBINED: &str = "combined";

impl Procedure {
    /// The EcoCAR 4-cycle: udds505 0.29, hwfet 0.12, us06_city 0.14,
    /// us06_highway 0.45 (city = 0.67·udds505 + 0.33·us06_city, highway =
    /// 0.22·hwfet + 0.78·us06_highway, combined = 0.43·city + 0.57·highway),
    /// from the EcoCAR pre-project study. No label.
    pub fn ecocar() -> Self {
        Procedure {
            name: "ecocar".into(),
            cycles: FOUR_CYCLE
                .iter()
                .map(|&(cycle, weight)| ProcedureCycle::standard(cycle, weight))
                .collect(),
            range_cycle: StandardCycle::Udds505.name().into(),
            label: None,
        }
    }

    /// The US EPA combined fuel economy (40 CFR Part 600): the city test on
    /// the UDDS and the highway test on the HWFET, weighted 0.55/0.45 on
    /// per-distance consumption — the combined mpg is the harmonic mean
    /// 1/(0.55/mpg_city + 0.45/mpg_highway). The city test is the FTP-75,
    /// whose bag weighting gives the UDDS's figures when no cold start is
    /// modelled (see [`StandardCycle::Ftp75`]). Figures are unadjusted: the
    /// label values derate them (5-cycle method), pevsize does not.
    pub fn epa_combined() -> Self {
        let [city, highway] = EPA_CITY_HIGHWAY_WEIGHTS;
        Procedure {
            name: "epa_combined".into(),
            cycles: vec![
                ProcedureCycle::standard(StandardCycle::Udds, city),
                ProcedureCycle::standard(StandardCycle::Hwfet, highway),
            ],
            range_cycle: StandardCycle::Udds.name().into(),
            label: Some(Label {
                style: LabelStyle::Epa,
                columns: vec![
                    column("city", LabelSource::Cycle(0)),
                    column("highway", LabelSource::Cycle(1)),
                    column(COMBINED, LabelSource::Weighted),
                ],
            }),
        }
    }

    /// WLTP (UN GTR No. 15) for a class 3b car: the WLTC 3b, one run,
    /// reported as its low, medium, high and extra-high phases and combined
    /// (the whole cycle).
    pub fn wltp() -> Self {
        Self::phased("wltp", StandardCycle::Wltc3b)
    }

    /// The NEDC (UN ECE R83/R101): one run, reported as its urban (`ece`,
    /// four ECE-15 cycles) and extra-urban (`eudc`) parts and combined.
    pub fn nedc() -> Self {
        Self::phased("nedc", StandardCycle::Nedc)
    }

    /// One standard cycle with weight 1 and an EU label of its phases and
    /// the whole cycle.
    fn phased(name: &str, cycle: StandardCycle) -> Self {
        let whole = ProcedureCycle::standard(cycle, 1.0);
        let mut columns: Vec<LabelColumn> = whole
            .phases
            .iter()
            .enumerate()
            .map(|(phase, p)| column(&p.label, LabelSource::Phase { cycle: 0, phase }))
            .collect();
        columns.push(column(COMBINED, LabelSource::Cycle(0)));
        Procedure {
            name: name.into(),
            cycles: vec![whole],
            range_cycle: cycle.name().into(),
            label: Some(Label {
                style: LabelStyle::Eu,
                columns,
            }),
        }
    }

    /// A preset by name (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "ecocar" => Ok(Self::ecocar()),
            "epa_combined" => Ok(Self::epa_combined()),
            "wltp" => Ok(Self::wltp()),
            "nedc" => Ok(Self::nedc()),
            other => Err(Error::invalid(
                "procedure.preset",
                format!("unknown preset `{other}` (presets: {})", PRESETS.join(", ")),
            )),
        }
    }

    /// One cycle, unweighted (reported without weighted figures).
    pub fn single(cycle: DriveCycle) -> Self {
        let range_cycle = cycle.name().to_string();
        Procedure {
            name: "single".into(),
            cycles: vec![ProcedureCycle::new(cycle, 0.0)],
            range_cycle,
            label: None,
        }
    }

    /// A procedure of `cycles` with their weights; `range_cycle` defaults to
    /// the first cycle. Cycle names must be unique, weights finite and ≥ 0.
    pub fn custom(cycles: Vec<ProcedureCycle>, range_cycle: Option<String>) -> Result<Self> {
        if cycles.is_empty() {
            return Err(Error::invalid(
                "procedure.cycles",
                "name at least one cycle",
            ));
        }
        for (i, c) in cycles.iter().enumerate() {
            if !(c.weight.is_finite() && c.weight >= 0.0) {
                return Err(Error::invalid(
                    format!("procedure.cycles[{i}].weight"),
                    format!("must be zero or positive, got {}", c.weight),
                ));
            }
            if cycles[..i].iter().any(|o| o.cycle.name() == c.cycle.name()) {
                return Err(Error::invalid(
                    format!("procedure.cycles[{i}].cycle"),
                    format!("`{}` is listed twice", c.cycle.name()),
                ));
            }
        }
        let first = cycles[0].cycle.name().to_string();
        Procedure {
            name: "custom".into(),
            cycles,
            range_cycle: first,
            label: None,
        }
        .with_range_cycle(range_cycle)
    }

    /// The same procedure reporting per-cycle ranges on `range_cycle`
    /// (`None`: unchanged), which must be one of its cycles.
    pub fn with_range_cycle(mut self, range_cycle: Option<String>) -> Result<Self> {
        if let Some(range_cycle) = range_cycle {
            if !self.cycles.iter().any(|c| c.cycle.name() == range_cycle) {
                return Err(Error::invalid(
                    "procedure.range_cycle",
                    format!("`{range_cycle}` is not one of the procedure's cycles"),
                ));
            }
            self.range_cycle = range_cycle;
        }
        Ok(self)
    }

    /// Whether every cycle carries a weight (the weighted figures and the
    /// requirement checks exist).
    pub fn is_weighted(&self) -> bool {
        !self.cycles.is_empty() && self.cycles.iter().all(|c| c.weight > 0.0)
    }

    /// Whether `cycles` are this procedure's, in order (only then do its
    /// label columns refer to them).
    pub fn is_prepared_as(&self, cycles: &[PreparedCycle]) -> bool {
        self.cycles.len() == cycles.len()
            && self
                .cycles
                .iter()
                .zip(cycles)
                .all(|(c, p)| c.cycle.name() == p.name && c.phases.len() == p.phases.len())
    }

    /// The cycles prepared under `scheme`, resampled to `dt_s` when given.
    pub fn prepare(&self, scheme: Scheme, dt_s: Option<f64>) -> Result<Vec<PreparedCycle>> {
        self.cycles
            .iter()
            .map(|c| PreparedCycle::phased(&c.cycle, c.weight, &c.phases, scheme, dt_s))
            .collect()
    }
}

fn column(label: &str, source: LabelSource) -> LabelColumn {
    LabelColumn {
        label: label.to_string(),
        source,
    }
}

/// A phase of a prepared cycle: its label and the number of steps from the
/// cycle's start to its end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PreparedPhase {
    /// Its label.
    pub label: String,
    /// Steps 0..end_step of the cycle belong to it or to earlier phases.
    pub end_step: usize,
}

/// A cycle prepared for simulation: its name, its weight in the procedure,
/// its shared kinematics and its phases.
#[derive(Debug, Clone)]
pub struct PreparedCycle {
    /// The cycle's report name.
    pub name: String,
    /// Weight on per-distance quantities, 0 when not weighted.
    pub weight: f64,
    /// Per-step kinematics, shared.
    pub kinematics: Arc<Kinematics>,
    /// Its phases, in order (empty: none).
    pub phases: Vec<PreparedPhase>,
    /// The forces on the first glider asked for ([`PreparedCycle::forces`]).
    forces: OnceLock<(Glider, CycleForces)>,
}

impl PreparedCycle {
    /// Prepares `cycle` under `scheme`, resampled to `dt_s` when given (it
    /// must not be coarser than the cycle's own step).
    pub fn new(cycle: &DriveCycle, weight: f64, scheme: Scheme, dt_s: Option<f64>) -> Result<Self> {
        Self::phased(cycle, weight, &[], scheme, dt_s)
    }

    /// Prepares `cycle` as [`PreparedCycle::new`] does, with `phases`: each
    /// holds the steps whose end lies after the previous phase's end and no
    /// later than its own (a step belongs to the phase of the sample it
    /// ends on). Phases must end in increasing order, each after at least
    /// one step, the last with the cycle.
    pub fn phased(
        cycle: &DriveCycle,
        weight: f64,
        phases: &[Phase],
        scheme: Scheme,
        dt_s: Option<f64>,
    ) -> Result<Self> {
        let resampled;
        let cycle = match dt_s {
            Some(dt_s) => {
                resampled = cycle.resampled(dt_s)?;
                &resampled
            }
            None => cycle,
        };
        Ok(PreparedCycle {
            name: cycle.name().to_string(),
            weight,
            kinematics: Arc::new(Kinematics::new(cycle, scheme)),
            phases: phase_steps(cycle, phases)?,
            forces: OnceLock::new(),
        })
    }

    /// The cycle's forces on `glider` ([`CycleForces::new`]). Those on the
    /// first glider asked for are kept, and every later call with a glider
    /// of the same force terms ([`Glider::same_step_terms`]: a sweep's
    /// designs, whatever their glider mass) shares them; any other glider's,
    /// or those after `kinematics` was replaced, are computed afresh.
    pub fn forces(&self, glider: &Glider) -> Cow<'_, CycleForces> {
        let compute = || CycleForces::new(self.kinematics.clone(), glider);
        let (kept_glider, kept) = self.forces.get_or_init(|| (glider.clone(), compute()));
        if kept_glider.same_step_terms(glider) && Arc::ptr_eq(kept.kinematics(), &self.kinematics) {
            Cow::Borrowed(kept)
        } else {
            Cow::Owned(compute())
        }
    }

    /// A standard cycle by name, unweighted.
    pub fn standard(cycle: StandardCycle, scheme: Scheme, dt_s: Option<f64>) -> Result<Self> {
        Self::new(&cycle.cycle(), 0.0, scheme, dt_s)
    }
}

/// The end step of each phase of `cycle` (see [`PreparedCycle::phased`]).
fn phase_steps(cycle: &DriveCycle, phases: &[Phase]) -> Result<Vec<PreparedPhase>> {
    let t = cycle.time_s();
    let tolerance_s = 1e-9 * cycle.duration_s();
    let mut out: Vec<PreparedPhase> = Vec::with_capacity(phases.len());
    for phase in phases {
        let end_step = t
            .partition_point(|&ti| ti - t[0] <= phase.end_s + tolerance_s)
            .saturating_sub(1);
        let previous = out.last().map_or(0, |p| p.end_step);
        if end_step <= previous {
            return Err(Error::invalid(
                "procedure.phases",
                format!(
                    "phase `{}` of `{}` ends at {} s, before any step of its own",
                    phase.label,
                    cycle.name(),
                    phase.end_s
                ),
            ));
        }
        out.push(PreparedPhase {
            label: phase.label.clone(),
            end_step,
        });
    }
    if out.last().is_some_and(|p| p.end_step != t.len() - 1) {
        return Err(Error::invalid(
            "procedure.phases",
            format!("the last phase of `{}` does not end with it", cycle.name()),
        ));
    }
    Ok(out)
}

/// Σ w·x over (weight, value) pairs.
pub fn weighted_sum(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    pairs.into_iter().map(|(w, x)| w * x).sum()
}

/// The weighted range 1/Σ(w_c/range_c), km.
pub fn weighted_range(pairs: impl IntoIterator<Item = (f64, f64)>) -> f64 {
    1.0 / pairs.into_iter().map(|(w, range)| w / range).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_are_shared_across_glider_masses_and_fresh_for_another_road_load() {
        let cycle = PreparedCycle::standard(StandardCycle::Hwfet, Scheme::Midpoint, None).unwrap();
        let glider = crate::Vehicle::ecocar_glider().glider;
        let heavier_drag = Glider {
            quadratic_n_per_mps2: 2.0 * glider.quadratic_n_per_mps2,
            ..glider.clone()
        };
        let fresh = |g: &Glider| CycleForces::new(cycle.kinematics.clone(), g);
        let first = cycle.forces(&glider);
        assert!(matches!(first, Cow::Borrowed(_)));
        assert_eq!(first.terms(), fresh(&glider).terms());
        assert!(matches!(cycle.forces(&glider), Cow::Borrowed(_)));
        let lighter = Glider {
            mass_kg: 0.5 * glider.mass_kg,
            gvwr_kg: 0.5 * glider.gvwr_kg,
            ..glider.clone()
        };
        let shared = cycle.forces(&lighter);
        assert!(matches!(shared, Cow::Borrowed(_)));
        assert_eq!(shared.terms(), fresh(&lighter).terms());
        let other = cycle.forces(&heavier_drag);
        assert!(matches!(other, Cow::Owned(_)));
        assert_eq!(other.terms(), fresh(&heavier_drag).terms());
        assert_ne!(other.terms(), first.terms());
        let mut replaced = cycle.clone();
        replaced.kinematics = Arc::new(Kinematics::new(
            &StandardCycle::Udds.cycle(),
            Scheme::Midpoint,
        ));
        assert_eq!(
            replaced.forces(&glider).terms().len(),
            replaced.kinematics.steps().len()
        );
    }

    #[test]
    fn ecocar_is_the_four_cycle_and_weighted() {
        let p = Procedure::ecocar();
        let names: Vec<&str> = p.cycles.iter().map(|c| c.cycle.name()).collect();
        assert_eq!(names, ["udds505", "hwfet", "us06_city", "us06_highway"]);
        assert!(p.is_weighted());
        assert_eq!(p.range_cycle, "udds505");
        assert!(!Procedure::single(StandardCycle::Udds.cycle()).is_weighted());
    }

    #[test]
    fn custom_procedures_are_checked() {
        let c = ProcedureCycle::standard;
        let ok = Procedure::custom(
            vec![c(StandardCycle::Udds, 0.55), c(StandardCycle::Hwfet, 0.45)],
            None,
        )
        .unwrap();
        assert_eq!(ok.range_cycle, "udds");
        let twice = Procedure::custom(
            vec![c(StandardCycle::Udds, 0.5), c(StandardCycle::Udds, 0.5)],
            None,
        );
        assert!(twice.unwrap_err().to_string().contains("listed twice"));
        let negative = Procedure::custom(vec![c(StandardCycle::Udds, -1.0)], None);
        assert!(negative
            .unwrap_err()
            .to_string()
            .starts_with("procedure.cycles[0].weight"));
        let unknown = Procedure::custom(vec![c(StandardCycle::Udds, 1.0)], Some("x".into()));
        assert!(unknown.is_err());
        assert!(Procedure::preset("wltp9").is_err());
    }

    #[test]
    fn every_preset_resolves_by_its_name_and_is_weighted() {
        for name in PRESETS {
            let p = Procedure::preset(name).unwrap();
            assert_eq!(p.name, name);
            assert!(p.is_weighted(), "{name}");
            let total: f64 = p.cycles.iter().map(|c| c.weight).sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "{name}: weights sum to {total}"
            );
            assert!(p.cycles.iter().any(|c| c.cycle.name() == p.range_cycle));
        }
        assert!(Procedure::ecocar().label.is_none());
    }

    #[test]
    fn epa_combined_labels_city_highway_and_the_weighting() {
        let p = Procedure::epa_combined();
        let names: Vec<&str> = p.cycles.iter().map(|c| c.cycle.name()).collect();
        assert_eq!(names, ["udds", "hwfet"]);
        let weights: Vec<f64> = p.cycles.iter().map(|c| c.weight).collect();
        assert_eq!(weights, [0.55, 0.45]);
        let label = p.label.unwrap();
        assert_eq!(label.style, LabelStyle::Epa);
        let columns: Vec<(&str, LabelSource)> = label
            .columns
            .iter()
            .map(|c| (c.label.as_str(), c.source))
            .collect();
        assert_eq!(
            columns,
            [
                ("city", LabelSource::Cycle(0)),
                ("highway", LabelSource::Cycle(1)),
                ("combined", LabelSource::Weighted),
            ]
        );
    }

    #[test]
    fn wltp_reports_its_phases_and_the_whole_cycle() {
        let p = Procedure::wltp();
        assert_eq!(p.cycles.len(), 1);
        let ends: Vec<(&str, f64)> = p.cycles[0]
            .phases
            .iter()
            .map(|ph| (ph.label.as_str(), ph.end_s))
            .collect();
        assert_eq!(
            ends,
            [
                ("low", 589.0),
                ("medium", 1022.0),
                ("high", 1477.0),
                ("extra_high", 1800.0)
            ]
        );
        let label = p.label.unwrap();
        assert_eq!(label.style, LabelStyle::Eu);
        let last = label.columns.last().unwrap();
        assert_eq!(
            (last.label.as_str(), last.source),
            (COMBINED, LabelSource::Cycle(0))
        );
        let nedc: Vec<String> = Procedure::nedc().cycles[0]
            .phases
            .iter()
            .map(|ph| ph.label.clone())
            .collect();
        assert_eq!(nedc, ["ece", "eudc"]);
    }

    #[test]
    fn phases_follow_the_cycle_when_it_is_resampled() {
        let p = Procedure::wltp();
        let ends = |dt_s| -> Vec<usize> {
            p.prepare(Scheme::Midpoint, dt_s).unwrap()[0]
                .phases
                .iter()
                .map(|ph| ph.end_step)
                .collect()
        };
        assert_eq!(ends(None), [589, 1022, 1477, 1800]);
        assert_eq!(ends(Some(0.5)), [1178, 2044, 2954, 3600]);
        assert!(p.is_prepared_as(&p.prepare(Scheme::Midpoint, None).unwrap()));
        let other = Procedure::nedc().prepare(Scheme::Midpoint, None).unwrap();
        assert!(!p.is_prepared_as(&other));
    }

    #[test]
    fn phases_must_cover_the_cycle_in_order() {
        let cycle = StandardCycle::Nedc.cycle();
        let phase = |label: &str, end_s| Phase {
            label: label.into(),
            end_s,
        };
        let prepare = |phases: &[Phase]| {
            PreparedCycle::phased(&cycle, 1.0, phases, Scheme::Midpoint, None)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        assert!(prepare(&[phase("a", 780.0), phase("b", 1179.0)]).is_ok());
        let short = prepare(&[phase("a", 780.0)]).unwrap_err();
        assert!(short.contains("does not end with it"), "{short}");
        let backwards = prepare(&[phase("a", 780.0), phase("b", 700.0)]).unwrap_err();
        assert!(
            backwards.contains("before any step of its own"),
            "{backwards}"
        );
    }

    #[test]
    fn a_preset_keeps_its_label_with_another_range_cycle() {
        let p = Procedure::epa_combined()
            .with_range_cycle(Some("hwfet".into()))
            .unwrap();
        assert_eq!(p.range_cycle, "hwfet");
        assert!(p.label.is_some());
        assert!(Procedure::epa_combined()
            .with_range_cycle(Some("us06".into()))
            .is_err());
    }
}
