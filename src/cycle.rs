//! Drive cycles (docs/model.md §1): sampled speed traces, the embedded standard
//! schedules (EPA UDDS, HWFET, US06; WLTC class 3b; NEDC) with their
//! sub-cycles (the EcoCAR 4-cycle and its weights, the FTP-75, the WLTC and
//! NEDC phases), a reader for user cycle files and resampling to a finer
//! step. Provenance of the data: `cycles/README.md`.
//!
//! File format: CSV with a header row; columns `time_s` and one of
//! `speed_mps`, `speed_kph`, `speed_mph`, and optionally `grade` (rise/run),
//! each once. Lines starting with `#` are comments.

mod standard;

use std::path::Path;
use std::str::FromStr;

use crate::error::{escaped, short, Error, Result};
use crate::units::{MPS_PER_KPH, MPS_PER_MPH};

pub(crate) use standard::unknown_cycle_hint;
pub use standard::{CyclePhase, StandardCycle, FOUR_CYCLE, NEDC_PHASES, WLTC3B_PHASES};

/// Highest plausible cycle speed, m/s (540 km/h): anything faster is a unit slip.
pub const MAX_SPEED_MPS: f64 = 150.0;

/// Most samples a resampled cycle may have (10 million: a 1 h cycle at
/// 0.36 ms).
pub const MAX_RESAMPLED_SAMPLES: f64 = 1e7;

/// A sampled speed trace: strictly increasing times, speeds ≥ 0, road grade.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveCycle {
    name: String,
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
    grade: Vec<f64>,
}

impl DriveCycle {
    /// Builds a cycle from samples; `grade` (rise/run) defaults to 0.
    ///
    /// Needs at least two samples, strictly increasing finite times, finite
    /// speeds ≥ 0 and finite grades of the same length.
    pub fn new(
        name: impl Into<String>,
        time_s: Vec<f64>,
        speed_mps: Vec<f64>,
        grade: Option<Vec<f64>>,
    ) -> Result<Self> {
        let name = name.into();
        let grade = grade.unwrap_or_else(|| vec![0.0; time_s.len()]);
        let fail = |message: String| Error::Cycle {
            name: name.clone(),
            message,
        };
        if time_s.len() < 2 {
            return Err(fail(format!(
                "needs at least 2 samples, has {}",
                time_s.len()
            )));
        }
        if speed_mps.len() != time_s.len() || grade.len() != time_s.len() {
            return Err(fail(
                "time, speed and grade columns differ in length".into(),
            ));
        }
        for (i, w) in time_s.windows(2).enumerate() {
            if !w[0].is_finite() || !w[1].is_finite() || w[1] <= w[0] {
                return Err(fail(format!(
                    "time must increase strictly: sample {} is {} s after {} s",
                    i + 1,
                    short(w[1]),
                    short(w[0])
                )));
            }
        }
        if let Some(i) = speed_mps.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(fail(format!(
                "speed at sample {i} is {}",
                short(speed_mps[i])
            )));
        }
        if let Some(i) = grade.iter().position(|g| !g.is_finite()) {
            return Err(fail(format!("grade at sample {i} is {}", short(grade[i]))));
        }
        if let Some(i) = speed_mps.iter().position(|v| *v > MAX_SPEED_MPS) {
            return Err(fail(format!(
                "speed at sample {i} is {} m/s, above the {MAX_SPEED_MPS} m/s a road vehicle cycle can have (wrong unit?)",
                short(speed_mps[i])
            )));
        }
        if speed_mps.iter().all(|v| *v == 0.0) {
            return Err(fail("the vehicle never moves (every speed is 0)".into()));
        }
        Ok(DriveCycle {
            name,
            time_s,
            speed_mps,
            grade,
        })
    }

    /// Reads a cycle file; the cycle is named after the file stem. Errors name
    /// the file and, for content errors, the line.
    pub fn from_csv_path(path: &Path) -> Result<Self> {
        let text = crate::config::read_text(path)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "cycle".into());
        Self::from_csv_str(&name, &text).map_err(|e| e.in_file(path.display().to_string()))
    }

    /// Parses cycle CSV text (see the module docs for the format).
    pub fn from_csv_str(name: &str, text: &str) -> Result<Self> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let columns = Columns::from_header(reader.headers().map_err(csv_error)?)?;
        let (mut time_s, mut speed_mps, mut grade) = (Vec::new(), Vec::new(), Vec::new());
        for record in reader.records() {
            let record = record.map_err(csv_error)?;
            let line = record.position().map_or(0, |p| p.line());
            let (t, v, g) = columns.parse(&record, line)?;
            if let Some(&last) = time_s.last() {
                if t <= last {
                    return Err(Error::Line {
                        line,
                        message: format!(
                            "time {} s does not come after {} s",
                            short(t),
                            short(last)
                        ),
                    });
                }
            }
            time_s.push(t);
            speed_mps.push(v);
            grade.push(g);
        }
        if time_s.len() < 2 {
            return Err(Error::Line {
                line: 1,
                message: format!("needs at least 2 data rows, found {}", time_s.len()),
            });
        }
        DriveCycle::new(name, time_s, speed_mps, Some(grade))
    }

    /// The cycle's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sample times, s.
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Sample speeds, m/s.
    pub fn speed_mps(&self) -> &[f64] {
        &self.speed_mps
    }

    /// Sample road grades (rise/run).
    pub fn grade(&self) -> &[f64] {
        &self.grade
    }

    /// Number of samples N.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Always false: a cycle has at least two samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Duration t_{N−1} − t_0, s.
    pub fn duration_s(&self) -> f64 {
        self.time_s[self.len() - 1] - self.time_s[0]
    }

    /// Number of samples at standstill (v = 0).
    pub fn idle_samples(&self) -> usize {
        self.speed_mps.iter().filter(|v| **v == 0.0).count()
    }

    /// Idle share, % of samples with v = 0.
    pub fn idle_pct(&self) -> f64 {
        100.0 * self.idle_samples() as f64 / self.len() as f64
    }

    /// Highest sample speed, m/s.
    pub fn max_speed_mps(&self) -> f64 {
        self.speed_mps.iter().copied().fold(0.0, f64::max)
    }

    /// The same cycle under another name.
    pub fn renamed(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Samples `first..=last` of the cycles `parts`, concatenated and re-timed
    /// to start at 0 with the original spacing inside each part and the
    /// first part's first spacing between parts.
    fn splice(name: &str, parts: &[(&DriveCycle, usize, usize)]) -> Result<Self> {
        let (mut time_s, mut speed_mps, mut grade) = (Vec::new(), Vec::new(), Vec::new());
        for &(cycle, first, last) in parts {
            let offset = match time_s.last() {
                None => cycle.time_s[first],
                Some(&t_end) => cycle.time_s[first] - t_end - (cycle.time_s[1] - cycle.time_s[0]),
            };
            for i in first..=last {
                time_s.push(cycle.time_s[i] - offset);
                speed_mps.push(cycle.speed_mps[i]);
                grade.push(cycle.grade[i]);
            }
        }
        DriveCycle::new(name, time_s, speed_mps, Some(grade))
    }

    /// Resamples to a finer step `dt_s` by linear interpolation of speed and
    /// grade on the original samples; the last original sample is always
    /// kept. A step equal to a uniform cycle's own returns it unchanged; a step
    /// coarser than the cycle's smallest step is an error.
    pub fn resampled(&self, dt_s: f64) -> Result<Self> {
        crate::error::require_positive("simulation.dt_s", dt_s)?;
        let min_step_s = self
            .time_s
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        if dt_s > min_step_s * (1.0 + 1e-9) {
            return Err(Error::invalid(
                "simulation.dt_s",
                format!(
                    "{} s is coarser than the cycle `{}` step of {} s; only finer steps are supported",
                    short(dt_s),
                    self.name,
                    short(min_step_s)
                ),
            ));
        }
        if (dt_s - min_step_s).abs() <= 1e-9 * min_step_s && self.is_uniform() {
            return Ok(self.clone());
        }
        let t0 = self.time_s[0];
        let t_end = self.time_s[self.len() - 1];
        let steps = (t_end - t0) / dt_s;
        if steps >= MAX_RESAMPLED_SAMPLES {
            return Err(Error::invalid(
                "simulation.dt_s",
                format!(
                    "{} s would split the cycle `{}` into more than {} steps",
                    short(dt_s),
                    self.name,
                    short(MAX_RESAMPLED_SAMPLES)
                ),
            ));
        }
        let count = (steps + 1e-9).floor() as usize;
        let mut time_s: Vec<f64> = (0..=count).map(|i| t0 + i as f64 * dt_s).collect();
        if t_end - time_s[count] > 1e-9 * dt_s {
            time_s.push(t_end);
        } else {
            time_s[count] = t_end;
        }
        let speed_mps = time_s
            .iter()
            .map(|&t| self.interpolate(&self.speed_mps, t))
            .collect();
        let grade = time_s
            .iter()
            .map(|&t| self.interpolate(&self.grade, t))
            .collect();
        DriveCycle::new(self.name.clone(), time_s, speed_mps, Some(grade))
    }

    fn is_uniform(&self) -> bool {
        let first = self.time_s[1] - self.time_s[0];
        self.time_s
            .windows(2)
            .all(|w| ((w[1] - w[0]) - first).abs() <= 1e-9 * first)
    }

    fn interpolate(&self, values: &[f64], t: f64) -> f64 {
        let i = self
            .time_s
            .partition_point(|&ti| ti <= t)
            .clamp(1, self.len() - 1);
        let (t0, t1) = (self.time_s[i - 1], self.time_s[i]);
        let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        values[i - 1] + w * (values[i] - values[i - 1])
    }
}

/// Column layout of a cycle file, from its header.
struct Columns {
    time: usize,
    speed: usize,
    mps_per_unit: f64,
    grade: Option<usize>,
}

impl Columns {
    fn from_header(header: &csv::StringRecord) -> Result<Self> {
        let (mut time, mut speed, mut grade) = (None, None, None);
        for (i, name) in header.iter().enumerate() {
            let taken = match name {
                "time_s" => time.replace(i).is_some(),
                "speed_mps" => speed.replace((i, 1.0)).is_some(),
                "speed_kph" => speed.replace((i, MPS_PER_KPH)).is_some(),
                "speed_mph" => speed.replace((i, MPS_PER_MPH)).is_some(),
                "grade" => grade.replace(i).is_some(),
                other => {
                    return Err(Error::Line {
                        line: 1,
                        message: escaped(format!(
                            "unknown column `{other}` (expected time_s, speed_mps|speed_kph|speed_mph, optional grade)"
                        )),
                    })
                }
            };
            if taken {
                return Err(Error::Line {
                    line: 1,
                    message: format!(
                        "column `{name}` comes after another column of the same quantity (give one time_s, one of speed_mps|speed_kph|speed_mph, at most one grade)"
                    ),
                });
            }
        }
        let missing = |what: &str| Error::Line {
            line: 1,
            message: format!("header has no {what} column"),
        };
        let time = time.ok_or_else(|| missing("time_s"))?;
        let (speed, mps_per_unit) =
            speed.ok_or_else(|| missing("speed_mps, speed_kph or speed_mph"))?;
        Ok(Columns {
            time,
            speed,
            mps_per_unit,
            grade,
        })
    }

    fn parse(&self, record: &csv::StringRecord, line: u64) -> Result<(f64, f64, f64)> {
        let field = |index: usize, what: &str| -> Result<f64> {
            let text = record.get(index).unwrap_or("");
            let value = f64::from_str(text).map_err(|_| Error::Line {
                line,
                message: format!("{what} `{text}` is not a number"),
            })?;
            if value.is_finite() {
                Ok(value)
            } else {
                Err(Error::Line {
                    line,
                    message: format!("{what} is {}", short(value)),
                })
            }
        };
        let time_s = field(self.time, "time")?;
        let speed = field(self.speed, "speed")?;
        if speed < 0.0 {
            return Err(Error::Line {
                line,
                message: format!("speed {} is negative", short(speed)),
            });
        }
        let grade = match self.grade {
            Some(i) => field(i, "grade")?,
            None => 0.0,
        };
        Ok((time_s, speed * self.mps_per_unit, grade))
    }
}

fn csv_error(e: csv::Error) -> Error {
    let line = e.position().map_or(0, |p| p.line());
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("has {len} fields, the header has {expected_len}")
        }
        _ => e.to_string(),
    };
    Error::Line { line, message }
}

/// A standard cycle by name, or else a cycle file at that path.
pub fn load_cycle(name_or_path: &str) -> Result<DriveCycle> {
    match name_or_path.parse::<StandardCycle>() {
        Ok(standard) => Ok(standard.cycle()),
        Err(unknown) => {
            let path = Path::new(name_or_path);
            if path.extension().is_some() || path.exists() {
                DriveCycle::from_csv_path(path)
            } else {
                Err(unknown)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_kph_and_mph_headers() {
        let kph = DriveCycle::from_csv_str("k", "time_s,speed_kph\n0,0\n1,36\n").unwrap();
        assert!((kph.speed_mps()[1] - 10.0).abs() < 1e-12);
        let mph =
            DriveCycle::from_csv_str("m", "time_s,speed_mph,grade\n0,0,0.01\n1,10,0.02\n").unwrap();
        assert!((mph.speed_mps()[1] - 4.4704).abs() < 1e-12);
        assert_eq!(mph.grade()[1], 0.02);
    }

    fn error_of(text: &str) -> String {
        DriveCycle::from_csv_str("bad", text)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn bad_rows_name_the_line_and_the_problem() {
        assert_eq!(
            error_of("time_s,speed_mps\n0,0\n1,-2\n"),
            "line 3: speed -2 is negative"
        );
        assert_eq!(
            error_of("time_s,speed_mps\n0,0\n2,1\n2,1\n"),
            "line 4: time 2 s does not come after 2 s"
        );
        assert_eq!(
            error_of("time_s,speed_mps\n0,0\n1,abc\n"),
            "line 3: speed `abc` is not a number"
        );
        assert_eq!(
            error_of("time_s,speed_mps\n0,0\n1,NaN\n"),
            "line 3: speed is NaN"
        );
        assert!(error_of("time_s,velocity\n0,0\n").starts_with("line 1: unknown column `velocity`"));
        assert_eq!(
            error_of("time_s,speed_mps\n"),
            "line 1: needs at least 2 data rows, found 0"
        );
        assert_eq!(
            error_of("time_s,speed_mps\n0,0\n1,2,3\n"),
            "line 3: has 3 fields, the header has 2"
        );
        // Huge numbers print short, not as 300 digits.
        let err = error_of("time_s,speed_mps\n1e300,0\n1e-300,1\n");
        assert_eq!(err, "line 3: time 1e-300 s does not come after 1e300 s");
    }

    #[test]
    fn a_header_gives_each_quantity_once() {
        for header in [
            "time_s,speed_mps,speed_kph",
            "time_s,speed_mph,speed_mph",
            "time_s,time_s,speed_mps",
            "time_s,speed_mps,grade,grade",
        ] {
            let err = error_of(&format!("{header}\n0,0,0,0\n1,1,1,1\n"));
            assert!(err.starts_with("line 1: column `"), "{err}");
            assert!(err.contains("same quantity"), "{err}");
        }
    }

    #[test]
    fn resampling_has_a_step_count_bound() {
        let c = DriveCycle::from_csv_str("r", "time_s,speed_mps\n0,0\n1000,2\n").unwrap();
        let err = c.resampled(1e-9).unwrap_err().to_string();
        assert_eq!(
            err,
            "simulation.dt_s: 1e-9 s would split the cycle `r` into more than 10000000 steps"
        );
        assert_eq!(c.resampled(1e-3).unwrap().len(), 1_000_001);
    }

    #[test]
    fn resampling_interpolates_and_keeps_the_end() {
        let c = DriveCycle::from_csv_str("r", "time_s,speed_mps\n0,0\n1,2\n2,0\n").unwrap();
        let fine = c.resampled(0.25).unwrap();
        assert_eq!(fine.len(), 9);
        assert!((fine.speed_mps()[2] - 1.0).abs() < 1e-12);
        assert_eq!(*fine.time_s().last().unwrap(), 2.0);
        assert!(c.resampled(2.0).is_err());
        assert_eq!(c.resampled(1.0).unwrap(), c);
    }
}
