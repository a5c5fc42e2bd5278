//! The standard cycles shipped with pevsize (docs/model.md §1): the EPA
//! schedules embedded from `cycles/`, the WLTC class 3b and the NEDC, and
//! the sub-cycles cut from them — the EcoCAR 4-cycle with its weights, the
//! FTP-75 and the WLTC and NEDC phases.

use std::fmt;
use std::str::FromStr;
use std::sync::{Arc, OnceLock};

use super::DriveCycle;
use crate::error::{Error, Result};

/// The cycles that ship with pevsize: the EPA schedules and the EcoCAR
/// sub-cycles, the FTP-75, the WLTC class 3b and the NEDC with their phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StandardCycle {
    /// Full UDDS (1370 samples).
    Udds,
    /// Full HWFET (766 samples).
    Hwfet,
    /// Full US06 (601 samples).
    Us06,
    /// UDDS samples 1..=505 (EcoCAR city part).
    Udds505,
    /// US06 samples 0..=131 then 497..=600.
    Us06City,
    /// US06 samples 132..=496.
    Us06Highway,
    /// The FTP-75 driving schedule: UDDS bags 1–2 (udds[0..=1369]) and bag 1
    /// again (udds[0..=505]) 1 s later. The 10-minute soak between them is
    /// left out and no cold start is modelled: bag 3 repeats bag 1 exactly,
    /// so the FTP's bag weighting gives the UDDS's per-distance figures.
    Ftp75,
    /// WLTC class 3b (UN GTR No. 15), 1801 samples (0..1800 s).
    Wltc3b,
    /// WLTC 3b low phase, samples 0..=589.
    Wltc3bLow,
    /// WLTC 3b medium phase, samples 590..=1022.
    Wltc3bMedium,
    /// WLTC 3b high phase, samples 1023..=1477.
    Wltc3bHigh,
    /// WLTC 3b extra-high phase, samples 1478..=1800.
    Wltc3bExtraHigh,
    /// NEDC (UN ECE R83/R101), 1180 samples (0..1179 s).
    Nedc,
    /// NEDC urban part: four ECE-15 cycles, samples 0..=780.
    NedcEce,
    /// NEDC extra-urban part (EUDC), samples 781..=1179.
    NedcEudc,
}

/// The EcoCAR 4-cycle: sub-cycles and their weights on per-distance quantities.
pub const FOUR_CYCLE: [(StandardCycle, f64); 4] = [
    (StandardCycle::Udds505, 0.29),
    (StandardCycle::Hwfet, 0.12),
    (StandardCycle::Us06City, 0.14),
    (StandardCycle::Us06Highway, 0.45),
];

/// A phase of a standard schedule: its label and its samples
/// `first..=last` (0-based, inclusive; at 1 Hz from 0 s these are also its
/// times in s).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CyclePhase {
    /// The phase's label (`low`, `eudc`, …); its sub-cycle is named
    /// `<schedule>_<label>`.
    pub label: &'static str,
    /// First sample.
    pub first: usize,
    /// Last sample.
    pub last: usize,
}

/// The four phases of the WLTC class 3b (UN GTR No. 15).
pub const WLTC3B_PHASES: [CyclePhase; 4] = [
    CyclePhase {
        label: "low",
        first: 0,
        last: 589,
    },
    CyclePhase {
        label: "medium",
        first: 590,
        last: 1022,
    },
    CyclePhase {
        label: "high",
        first: 1023,
        last: 1477,
    },
    CyclePhase {
        label: "extra_high",
        first: 1478,
        last: 1800,
    },
];

/// The two parts of the NEDC: four ECE-15 urban cycles and the EUDC.
pub const NEDC_PHASES: [CyclePhase; 2] = [
    CyclePhase {
        label: "ece",
        first: 0,
        last: 780,
    },
    CyclePhase {
        label: "eudc",
        first: 781,
        last: 1179,
    },
];

const UDDS_CSV: &str = include_str!("../../cycles/udds.csv");
const HWFET_CSV: &str = include_str!("../../cycles/hwfet.csv");
const US06_CSV: &str = include_str!("../../cycles/us06.csv");
const WLTC3B_CSV: &str = include_str!("../../cycles/wltc3b.csv");
const NEDC_CSV: &str = include_str!("../../cycles/nedc.csv");

/// Where a standard cycle's samples come from.
enum Source {
    /// An embedded schedule file.
    File(&'static str),
    /// Sample ranges `first..=last` of another standard cycle, in order.
    Parts(StandardCycle, &'static [(usize, usize)]),
    /// A phase of another standard cycle.
    Phase(StandardCycle, usize),
}

impl StandardCycle {
    /// Every standard cycle: the four EcoCAR sub-cycles first, then the EPA
    /// schedules, the WLTC 3b and the NEDC, each followed by its parts.
    pub const ALL: [StandardCycle; 15] = [
        StandardCycle::Udds505,
        StandardCycle::Hwfet,
        StandardCycle::Us06City,
        StandardCycle::Us06Highway,
        StandardCycle::Udds,
        StandardCycle::Us06,
        StandardCycle::Ftp75,
        StandardCycle::Wltc3b,
        StandardCycle::Wltc3bLow,
        StandardCycle::Wltc3bMedium,
        StandardCycle::Wltc3bHigh,
        StandardCycle::Wltc3bExtraHigh,
        StandardCycle::Nedc,
        StandardCycle::NedcEce,
        StandardCycle::NedcEudc,
    ];

    /// The name used in files, on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            StandardCycle::Udds => "udds",
            StandardCycle::Hwfet => "hwfet",
            StandardCycle::Us06 => "us06",
            StandardCycle::Udds505 => "udds505",
            StandardCycle::Us06City => "us06_city",
            StandardCycle::Us06Highway => "us06_highway",
            StandardCycle::Ftp75 => "ftp75",
            StandardCycle::Wltc3b => "wltc3b",
            StandardCycle::Wltc3bLow => "wltc3b_low",
            StandardCycle::Wltc3bMedium => "wltc3b_medium",
            StandardCycle::Wltc3bHigh => "wltc3b_high",
            StandardCycle::Wltc3bExtraHigh => "wltc3b_extra_high",
            StandardCycle::Nedc => "nedc",
            StandardCycle::NedcEce => "nedc_ece",
            StandardCycle::NedcEudc => "nedc_eudc",
        }
    }

    /// The phases of a schedule that has them (WLTC 3b, NEDC), in order;
    /// they partition its samples.
    pub fn phases(self) -> &'static [CyclePhase] {
        match self {
            StandardCycle::Wltc3b => &WLTC3B_PHASES,
            StandardCycle::Nedc => &NEDC_PHASES,
            _ => &[],
        }
    }

    fn source(self) -> Source {
        use StandardCycle::*;
        match self {
            Udds => Source::File(UDDS_CSV),
            Hwfet => Source::File(HWFET_CSV),
            Us06 => Source::File(US06_CSV),
            Wltc3b => Source::File(WLTC3B_CSV),
            Nedc => Source::File(NEDC_CSV),
            Udds505 => Source::Parts(Udds, &[(1, 505)]),
            Us06City => Source::Parts(Us06, &[(0, 131), (497, 600)]),
            Us06Highway => Source::Parts(Us06, &[(132, 496)]),
            Ftp75 => Source::Parts(Udds, &[(0, 1369), (0, 505)]),
            Wltc3bLow => Source::Phase(Wltc3b, 0),
            Wltc3bMedium => Source::Phase(Wltc3b, 1),
            Wltc3bHigh => Source::Phase(Wltc3b, 2),
            Wltc3bExtraHigh => Source::Phase(Wltc3b, 3),
            NedcEce => Source::Phase(Nedc, 0),
            NedcEudc => Source::Phase(Nedc, 1),
        }
    }

    /// The cycle's samples (parsed once from the data embedded in the binary).
    pub fn cycle(self) -> DriveCycle {
        (*self.shared()).clone()
    }

    /// The cycle's samples, shared: every call hands out the one copy parsed
    /// from the data embedded in the binary (a procedure built per design
    /// copies no samples).
    pub fn shared(self) -> Arc<DriveCycle> {
        static PARSED: [OnceLock<Arc<DriveCycle>>; StandardCycle::ALL.len()] =
            [const { OnceLock::new() }; StandardCycle::ALL.len()];
        PARSED[self as usize]
            .get_or_init(|| Arc::new(self.build()))
            .clone()
    }

    fn build(self) -> DriveCycle {
        let built = match self.source() {
            Source::File(text) => DriveCycle::from_csv_str(self.name(), text),
            Source::Parts(parent, ranges) => {
                let parent = parent.cycle();
                let parts: Vec<_> = ranges.iter().map(|&(a, b)| (&parent, a, b)).collect();
                DriveCycle::splice(self.name(), &parts)
            }
            Source::Phase(parent, index) => {
                let phase = parent.phases()[index];
                DriveCycle::splice(self.name(), &[(&parent.cycle(), phase.first, phase.last)])
            }
        };
        built.expect("embedded cycle data and sub-cycle bounds are valid")
    }
}

impl fmt::Display for StandardCycle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What an unknown cycle name could have been: the standard cycles, a CSV
/// file, or — for a test procedure's name — `--procedure`.
pub(crate) fn unknown_cycle_hint(name: &str) -> String {
    let names: Vec<&str> = StandardCycle::ALL.iter().map(|c| c.name()).collect();
    let procedure = if crate::procedure::PRESETS.contains(&name) {
        format!("`{name}` is a test procedure: use `--procedure {name}`; ")
    } else {
        String::new()
    };
    format!(
        "{procedure}standard cycles: {}; or a path to a .csv file",
        names.join(", ")
    )
}

impl FromStr for StandardCycle {
    type Err = Error;

    fn from_str(name: &str) -> Result<Self> {
        StandardCycle::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| Error::UnknownCycle(name.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cycle::load_cycle;

    #[test]
    fn an_unknown_cycle_lists_every_standard_cycle_and_points_a_procedure_at_its_option() {
        let message = "wltp".parse::<StandardCycle>().unwrap_err().to_string();
        for cycle in StandardCycle::ALL {
            assert!(message.contains(cycle.name()), "{message}");
        }
        assert!(message.contains("use `--procedure wltp`"), "{message}");
        let message = "udds2".parse::<StandardCycle>().unwrap_err().to_string();
        assert!(!message.contains("--procedure"), "{message}");
    }
    use crate::units::MPS_PER_KPH;

    #[test]
    fn standard_cycles_have_the_documented_sample_counts() {
        let counts = [
            (StandardCycle::Udds, 1370),
            (StandardCycle::Hwfet, 766),
            (StandardCycle::Us06, 601),
            (StandardCycle::Udds505, 505),
            (StandardCycle::Us06City, 236),
            (StandardCycle::Us06Highway, 365),
            (StandardCycle::Ftp75, 1370 + 506),
            (StandardCycle::Wltc3b, 1801),
            (StandardCycle::Wltc3bLow, 590),
            (StandardCycle::Wltc3bMedium, 433),
            (StandardCycle::Wltc3bHigh, 455),
            (StandardCycle::Wltc3bExtraHigh, 323),
            (StandardCycle::Nedc, 1180),
            (StandardCycle::NedcEce, 781),
            (StandardCycle::NedcEudc, 399),
        ];
        assert_eq!(counts.len(), StandardCycle::ALL.len());
        for (cycle, n) in counts {
            let c = cycle.cycle();
            assert_eq!(c.len(), n, "{cycle}");
            assert_eq!(c.time_s()[0], 0.0, "{cycle} starts at 0");
            assert_eq!(c.duration_s(), (n - 1) as f64, "{cycle} is re-timed at 1 s");
        }
    }

    #[test]
    fn four_cycle_weights_sum_to_one_and_match_city_highway_split() {
        let total: f64 = FOUR_CYCLE.iter().map(|(_, w)| w).sum();
        assert!((total - 1.0).abs() < 1e-12);
        let city = 0.43;
        let highway = 0.57;
        let expected = [city * 0.67, highway * 0.22, city * 0.33, highway * 0.78];
        for ((_, w), e) in FOUR_CYCLE.iter().zip(expected) {
            // The report rounds the products to two decimals and moves 0.005
            // from hwfet to us06_highway so that they sum to one.
            assert!((w - e).abs() < 0.006, "{w} vs {e}");
        }
    }

    #[test]
    fn us06_city_joins_both_ends_of_us06() {
        let us06 = StandardCycle::Us06.cycle();
        let city = StandardCycle::Us06City.cycle();
        assert_eq!(city.speed_mps()[131], us06.speed_mps()[131]);
        assert_eq!(city.speed_mps()[132], us06.speed_mps()[497]);
        assert_eq!(city.time_s()[132], 132.0);
    }

    #[test]
    fn ftp75_is_the_udds_then_its_first_505_s_again() {
        let udds = StandardCycle::Udds.cycle();
        let ftp = StandardCycle::Ftp75.cycle();
        assert_eq!(&ftp.speed_mps()[..1370], udds.speed_mps());
        assert_eq!(&ftp.speed_mps()[1370..], &udds.speed_mps()[..=505]);
        assert_eq!(ftp.time_s()[1370], 1370.0);
    }

    #[test]
    fn wltc_and_nedc_speeds_are_their_tabulated_kph_bit_for_bit() {
        // WLTC 3b to 0.1 km/h; the NEDC's ramps are tabulated to up to five
        // decimals. Each speed is the km/h value times MPS_PER_KPH exactly:
        // what the reader makes of it under a `speed_kph` header.
        for (cycle, decimals) in [(StandardCycle::Wltc3b, 1), (StandardCycle::Nedc, 5)] {
            let scale = 10f64.powi(decimals);
            for &v in cycle.cycle().speed_mps() {
                let kph = (v / MPS_PER_KPH * scale).round() / scale;
                assert_eq!(kph * MPS_PER_KPH, v, "{cycle}: {kph} km/h");
            }
        }
    }

    #[test]
    fn phases_partition_their_schedule_and_name_its_sub_cycles() {
        for parent in [StandardCycle::Wltc3b, StandardCycle::Nedc] {
            let whole = parent.cycle();
            let phases = parent.phases();
            assert_eq!(phases[0].first, 0);
            assert_eq!(phases.last().unwrap().last, whole.len() - 1);
            for w in phases.windows(2) {
                assert_eq!(w[1].first, w[0].last + 1, "{parent}");
            }
            let mut parts_m = 0.0;
            for phase in phases {
                let name = format!("{parent}_{}", phase.label);
                let sub = load_cycle(&name).unwrap();
                assert_eq!(
                    sub.speed_mps(),
                    &whole.speed_mps()[phase.first..=phase.last]
                );
                // Every phase starts and ends at rest, so the junctions
                // carry no distance.
                assert_eq!(sub.speed_mps()[0], 0.0, "{name}");
                assert_eq!(*sub.speed_mps().last().unwrap(), 0.0, "{name}");
                parts_m += sub.speed_mps().iter().sum::<f64>();
            }
            let whole_m: f64 = whole.speed_mps().iter().sum();
            assert!((parts_m - whole_m).abs() < 1e-9 * whole_m, "{parent}");
        }
    }
}
