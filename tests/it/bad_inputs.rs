//! The catalogue of bad inputs (issue 9): each case writes a few files in
//! a fresh folder, runs the built CLI on them and expects exit code 2, one
//! line `pevsize: …` on stderr containing the expected text (which names
//! the file and the key or line, or the option), and no file left behind.
//! Every run has a memory limit and a time limit, so a case that used to
//! hang or exhaust memory fails instead of stalling the suite.
//!
//! To add a case, add one line to [`CASES`]: in file contents, `@V` stands
//! for the folder of the shipped vehicle files.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{assert_ok, pevsize, pevsize_after, root};

/// One bad input.
struct Case {
    /// What is wrong (also the test's label).
    name: &'static str,
    /// Files written before the run: (name, contents with `@V`).
    files: &'static [(&'static str, &'static str)],
    /// Files made by code (large, generated or special files).
    setup: fn(&Path),
    /// The CLI arguments.
    args: &'static [&'static str],
    /// Text the one-line error must contain.
    expected: &'static str,
}

/// A case whose files are all written out in `files`.
const fn case(
    name: &'static str,
    files: &'static [(&'static str, &'static str)],
    args: &'static [&'static str],
    expected: &'static str,
) -> Case {
    Case {
        name,
        files,
        setup: |_| {},
        args,
        expected,
    }
}

/// A case that also runs `setup` in its folder.
const fn made(
    name: &'static str,
    setup: fn(&Path),
    args: &'static [&'static str],
    expected: &'static str,
) -> Case {
    Case {
        name,
        files: &[],
        setup,
        args,
        expected,
    }
}

const HRV: &str = "extends = \"@V/hrv.toml\"\n";
const SIM: &[&str] = &["simulate", "car.toml"];
const SWEEP: &[&str] = &["sweep", "car.toml", "-o", "out"];
const CYCLES: &[&str] = &["cycles", "bad.csv"];

/// `car.toml`: the HR-V with `body` appended (the macro keeps it a const).
macro_rules! hrv {
    ($body:expr) => {
        &[("car.toml", concat!("extends = \"@V/hrv.toml\"\n", $body))]
    };
}

/// `car.toml`: the PHEV with `body` appended.
macro_rules! phev {
    ($body:literal) => {
        &[("car.toml", concat!("extends = \"@V/phev.toml\"\n", $body))]
    };
}

/// `bad.csv` with `text`.
macro_rules! csv {
    ($text:literal) => {
        &[("bad.csv", $text)]
    };
}

/// A `[sweep]` over the HR-V with the axes `axes`.
macro_rules! sweep {
    ($axes:literal) => {
        hrv!(concat!(
            "[sweep]\nobjectives = [\"energy_wh_per_km\", \"accel_0_60_mph_s\"]\naxes = [",
            $axes,
            "]\n"
        ))
    };
}

#[rustfmt::skip]
const CASES: &[Case] = &[
    // TOML syntax, keys and types.
    case("toml syntax", &[("car.toml", "[glider\nmass_kg = 1\n")], SIM, "car.toml: line 1, column"),
    case("unknown top-level key", hrv!("colour = \"red\"\n"), SIM, "car.toml: colour: unknown field `colour`"),
    case("unknown key in a table", hrv!("[glider]\nmassa_kg = 1.0\n"), SIM, "car.toml: glider.massa_kg: unknown field"),
    case("wrong type", hrv!("[glider]\nmass_kg = \"heavy\"\n"), SIM, "car.toml: glider.mass_kg: invalid type"),
    case("negative huge value, short", hrv!("[glider]\nmass_kg = -1e300\n"), SIM, "car.toml: glider.mass_kg: must be a positive number, got -1e300"),
    case("nan value", hrv!("[glider]\nmass_kg = nan\n"), SIM, "car.toml: glider.mass_kg: must be a positive number, got NaN"),
    case("infinite value", hrv!("[glider]\ncda_m2 = inf\n"), SIM, "car.toml: glider.cda_m2: must be a positive number, got inf"),
    // Files: extends, sizes, kinds.
    case("extends not a string", &[("car.toml", "extends = 5\n")], SIM, "car.toml: extends: must be a file path string"),
    case("extends a missing file", &[("car.toml", "extends = \"nope.toml\"\n")], SIM, "car.toml: extends: cannot read base file nope.toml: No such file"),
    case("extends in a cycle", &[("car.toml", "extends = \"b.toml\"\n"), ("b.toml", "extends = \"car.toml\"\n")], SIM, "extends: files extend each other in a cycle"),
    case("extends /dev/zero", &[("car.toml", "extends = \"/dev/zero\"\n")], SIM, "car.toml: extends: cannot read base file /dev/zero: is not a regular file (it is a character device)"),
    made("extends chain 20000 files deep", chain_20000, &["simulate", "c0.toml"], "c63.toml: extends: the chain of base files is more than 64 files deep"),
    made("extends a named pipe", fifo_base, SIM, "car.toml: extends: cannot read base file pipe.toml: is not a regular file (it is a named pipe)"),
    made("vehicle file over 16 MiB", huge_file, SIM, "car.toml: is larger than 16 MiB"),
    case("control character in a string", &[("car.toml", "name = \"a\u{0}b\"\n")], SIM, "car.toml: line 1, column"),
    made("vehicle file not UTF-8 bytes", latin1_file, SIM, "car.toml: is not UTF-8 text"),
    made("vehicle file is a folder", |dir| mkdir(&dir.join("car.toml")), SIM, "car.toml: is not a regular file (it is a folder)"),
    case("cell file /dev/zero", phev!("[battery]\ncell = \"/dev/zero\"\n"), SIM, "car.toml: battery.cell: cannot read cell file /dev/zero: is not a regular file"),
    case("cell file /dev/zero in a sweep", phev!("[battery]\ncell = \"/dev/zero\"\n"), SWEEP, "car.toml: battery.cell: cannot read cell file /dev/zero: is not a regular file"),
    case("cell file missing", phev!("[battery]\ncell = \"none.toml\"\n"), SIM, "car.toml: battery.cell: cannot read cell file"),
    case("cell file unknown key", &[("car.toml", "extends = \"@V/phev.toml\"\n[battery]\ncell = \"cell.toml\"\n"), ("cell.toml", "bogus = 1\n")], SIM, "cell.toml: battery.cell.bogus: unknown field"),
    // Simulation steps.
    case("dt_s = 1e-9", hrv!("[simulation]\ndt_s = 1e-9\n"), SIM, "car.toml: simulation.dt_s: 1e-9 s would split the cycle"),
    case("dt_s negative", hrv!("[simulation]\ndt_s = -1.0\n"), SIM, "car.toml: simulation.dt_s: must be a positive number, got -1"),
    case("wot_dt_s = 1e-9", hrv!("[simulation]\nwot_dt_s = 1e-9\n"), SIM, "car.toml: simulation.wot_dt_s: must be at least 0.0001, got 1e-9"),
    // Cycle files.
    case("two speed columns", csv!("time_s,speed_mps,speed_kph\n0,0,0\n1,1,3.6\n"), CYCLES, "bad.csv: line 1: column `speed_kph` comes after another column of the same quantity"),
    case("repeated column", csv!("time_s,time_s,speed_mps\n0,0,0\n1,1,1\n"), CYCLES, "bad.csv: line 1: column `time_s` comes after"),
    case("unknown column", csv!("time_s,velocity\n0,0\n1,1\n"), CYCLES, "bad.csv: line 1: unknown column `velocity`"),
    case("no speed column", csv!("time_s,grade\n0,0\n1,0\n"), CYCLES, "bad.csv: line 1: header has no speed_mps, speed_kph or speed_mph column"),
    case("speed not a number", csv!("time_s,speed_mps\n0,0\n1,abc\n"), CYCLES, "bad.csv: line 3: speed `abc` is not a number"),
    case("negative speed, short", csv!("time_s,speed_mps\n0,0\n1,-1e300\n"), CYCLES, "bad.csv: line 3: speed -1e300 is negative"),
    case("time not increasing", csv!("time_s,speed_mps\n0,0\n2,1\n1,1\n"), CYCLES, "bad.csv: line 4: time 1 s does not come after 2 s"),
    case("ragged row", csv!("time_s,speed_mps\n0,0\n1,2,3\n"), CYCLES, "bad.csv: line 3: has 3 fields, the header has 2"),
    case("no data rows", csv!("time_s,speed_mps\n"), CYCLES, "bad.csv: line 1: needs at least 2 data rows"),
    case("speed in the wrong unit, short", csv!("time_s,speed_mps\n0,0\n1,1e300\n"), CYCLES, "bad.csv: cycle `bad`: speed at sample 1 is 1e300 m/s"),
    case("cycle file is a device", &[], &["cycles", "/dev/zero"], "/dev/zero: is not a regular file (it is a character device)"),
    case("escape bytes in a header", csv!("time_s,sp\x1b[31med\n0,0\n1,1\n"), CYCLES, "bad.csv: line 1: unknown column `sp\\u{1b}[31med`"),
    made("a 5000-character column name", long_column, CYCLES, "bad.csv: line 1: unknown column `xxxxxxxx"),
    case("a newline in a quoted column name", csv!("time_s,\"sp\need\"\n0,0\n1,1\n"), CYCLES, "bad.csv: line 1: unknown column `sp\\need`"),
    case("unknown cycle name", hrv!(""), &["simulate", "car.toml", "--cycle", "udds600"], "unknown cycle `udds600`"),
    // Sweep tables.
    case("no [sweep] table", &[("car.toml", "extends = \"@V/bev.toml\"\n")], &["sweep", "car.toml", "-o", "out"], "car.toml: sweep: the vehicle file has no [sweep] table"),
    made("grid over 2^64 designs", huge_grid, SWEEP, "car.toml: sweep.axes: the grid has more than 2^64 designs"),
    case("integer range of 1e12 values", phev!("[sweep]\naxes = [{ path = \"battery.series\", from = 1, to = 1000000000000, step = 1 }]\n"), SWEEP, "car.toml: sweep.axes.battery.series: the range has more than 10000000 values"),
    case("integer range i64::MIN..i64::MAX", phev!("[sweep]\naxes = [{ path = \"battery.series\", from = -9223372036854775808, to = 9223372036854775807, step = 1 }]\n"), SWEEP, "car.toml: sweep.axes.battery.series: the range has more than 10000000 values"),
    case("whole float repeating an integer", phev!("[sweep]\naxes = [{ path = \"battery.series\", values = [84, 84.0] }]\n"), SWEEP, "car.toml: sweep.axes.battery.series: `84` is listed twice"),
    case("fraction on an integer axis", phev!("[sweep]\naxes = [{ path = \"battery.series\", values = [84, 100.5] }]\n"), SWEEP, "car.toml: sweep.axes.battery.series: is an integer field, got the non-integer value 100.5"),
    made("200 000 values with one repeat", long_values, SWEEP, "car.toml: sweep.axes.glider.mass_kg: `1000` is listed twice"),
    case("zero step", sweep!("{ path = \"glider.mass_kg\", from = 1.0, to = 2.0, step = 0.0 }"), SWEEP, "car.toml: sweep.axes.glider.mass_kg: step must be positive, got 0"),
    case("unknown axis path", sweep!("{ path = \"wing.span_m\", values = [1.0] }"), SWEEP, "car.toml: sweep.axes.wing.span_m: unknown field: `wing.span_m` is not a numeric field of a vehicle file"),
    case("axis on a string field", sweep!("{ path = \"simulation.scheme\", values = [1.0] }"), SWEEP, "car.toml: sweep.axes.simulation.scheme: unknown field: `simulation.scheme` is not a numeric field"),
    case("a newline in an axis path", sweep!("{ path = \"\\ngine.displacement_l\", values = [1.0] }"), SWEEP, "car.toml: sweep.axes.\\ngine.displacement_l: unknown field"),
    case("axis listed twice", sweep!("{ path = \"glider.mass_kg\", values = [1.0] }, { path = \"glider.mass_kg\", values = [2.0] }"), SWEEP, "car.toml: sweep.axes: `glider.mass_kg` is listed twice"),
    case("unknown objective", hrv!("[sweep]\nobjectives = [\"beauty\"]\n"), SWEEP, "car.toml: sweep.objectives"),
    case("unknown sweep key", hrv!("[sweep]\nspeed = 1\n"), SWEEP, "car.toml: sweep.speed: unknown field"),
    // Command-line options.
    case("--threads 20000", hrv!(""), &["sweep", "car.toml", "-o", "out", "--threads", "20000"], "--threads 20000: at most 1024 worker threads"),
    case("--shard 3/3", hrv!(""), &["sweep", "car.toml", "--shard", "3/3"], "invalid value '3/3' for '--shard <K/N|auto>': shard: expected K/N with 0 <= K < N, got `3/3` (see `pevsize sweep --help`)"),
    case("unknown option", hrv!(""), &["simulate", "car.toml", "--bogus"], "unexpected argument '--bogus' found (see `pevsize simulate --help`)"),
    case("missing argument", &[], &["simulate"], "the following required arguments were not provided: <VEHICLE> (see `pevsize simulate --help`)"),
    case("map --speeds 100000000", hrv!(""), &["map", "car.toml", "--speeds", "100000000"], "--speeds 100000000 and --torques 40: more than 1000000 map points"),
    case("map --torques u64::MAX", hrv!(""), &["map", "car.toml", "--torques", "18446744073709551615"], "--torques 18446744073709551615: more than 1000000 map points"),
    made("--trace onto a folder", |dir| { write(dir, "car.toml", HRV); mkdir(&dir.join("t.csv")) }, &["simulate", "car.toml", "--trace", "t.csv"], "cannot write trace t.csv: Is a directory"),
    // Shard folders for merge.
    made("merge: missing summary.json", |dir| { shard(dir, "s0"); remove(&dir.join("s0/summary.json")) }, &["merge", "s0", "-o", "m"], "no finished shard: no folder has a summary.json (s0)"),
    made("merge: garbage summary.json", |dir| { shard(dir, "s0"); write(dir, "s0/summary.json", "{ not json") }, &["merge", "s0", "-o", "m"], "s0: summary.json is not a sweep summary"),
    made("merge: missing front.csv", |dir| { shard(dir, "s0"); remove(&dir.join("s0/front.csv")) }, &["merge", "s0", "-o", "m"], "s0: cannot read front.csv"),
    made("merge: garbage front.csv", |dir| { shard(dir, "s0"); write(dir, "s0/front.csv", "\u{1}\u{2}garbage\n1,2\n") }, &["merge", "s0", "-o", "m"], "s0: "),
];

#[test]
fn every_bad_input_is_one_line_exit_2_and_leaves_nothing() {
    let failures: Vec<String> = CASES.iter().filter_map(|c| check(c).err()).collect();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
}

#[test]
fn the_catalogue_is_large_and_its_names_are_unique() {
    let names: BTreeSet<&str> = CASES.iter().map(|c| c.name).collect();
    assert_eq!(names.len(), CASES.len());
    assert!(CASES.len() >= 40, "{} cases", CASES.len());
}

/// Runs one case; the error says which and why.
fn check(case: &Case) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = root().join("vehicles");
    for (name, text) in case.files {
        write(
            dir.path(),
            name,
            &text.replace("@V", &vehicles.display().to_string()),
        );
    }
    (case.setup)(dir.path());
    let before = tree(dir.path());
    let fail = |why: String| format!("  {}: {why}", case.name);
    let (code, stderr) = run_bounded(dir.path(), case.args).map_err(fail)?;
    let after = tree(dir.path());
    let stderr = String::from_utf8_lossy(&stderr);
    if code != Some(2) {
        return Err(fail(format!("exit {code:?}, stderr {stderr:?}")));
    }
    if !stderr.starts_with("pevsize: ") || stderr.lines().count() != 1 {
        return Err(fail(format!("not one `pevsize: ` line: {stderr:?}")));
    }
    if !stderr.contains(case.expected) {
        return Err(fail(format!("{stderr:?} lacks {:?}", case.expected)));
    }
    if before != after {
        let new: Vec<_> = after.difference(&before).collect();
        return Err(fail(format!("left files behind: {new:?}")));
    }
    Ok(())
}

/// Largest address space of a run, KiB (the CLI needs well under 1 GiB).
const MEMORY_LIMIT_KIB: u64 = 4 << 20;
/// Longest run: every case fails in milliseconds; this only catches hangs.
const TIME_LIMIT: Duration = Duration::from_secs(20);

/// Runs the CLI in `dir` under the memory and time limits; its exit code
/// (None when killed) and stderr.
fn run_bounded(dir: &Path, args: &[&str]) -> Result<(Option<i32>, Vec<u8>), String> {
    let mut child = pevsize_after(&format!("ulimit -v {MEMORY_LIMIT_KIB}"), dir, args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run: {e}"))?;
    let mut stderr_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = stderr_pipe.read_to_end(&mut bytes);
        bytes
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > TIME_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("still running after {TIME_LIMIT:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Ok((status.code(), reader.join().unwrap()))
}

/// Every path under `dir`, relative.
fn tree(dir: &Path) -> BTreeSet<PathBuf> {
    let mut paths = BTreeSet::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        for entry in std::fs::read_dir(&folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() && !path.is_symlink() {
                pending.push(path.clone());
            }
            paths.insert(path.strip_prefix(dir).unwrap().to_path_buf());
        }
    }
    paths
}

/// Writes `dir/name` with `text`, `@V` replaced by the vehicles folder.
fn write(dir: &Path, name: &str, text: &str) {
    let vehicles = root().join("vehicles");
    let text = text.replace("@V", &vehicles.display().to_string());
    std::fs::write(dir.join(name), text).unwrap();
}

fn mkdir(path: &Path) {
    std::fs::create_dir_all(path).unwrap();
}

fn remove(path: &Path) {
    std::fs::remove_file(path).unwrap();
}

fn chain_20000(dir: &Path) {
    for i in 0..20_000 {
        write(
            dir,
            &format!("c{i}.toml"),
            &format!("extends = \"c{}.toml\"\n", i + 1),
        );
    }
}

fn fifo_base(dir: &Path) {
    write(dir, "car.toml", "extends = \"pipe.toml\"\n");
    let made = Command::new("mkfifo")
        .arg(dir.join("pipe.toml"))
        .status()
        .unwrap();
    assert!(made.success());
}

fn huge_file(dir: &Path) {
    let file = std::fs::File::create(dir.join("car.toml")).unwrap();
    file.set_len(17 << 20).unwrap();
}

fn latin1_file(dir: &Path) {
    std::fs::write(dir.join("car.toml"), b"name = \"Citro\xebn\"\n").unwrap();
}

fn long_column(dir: &Path) {
    write(
        dir,
        "bad.csv",
        &format!("time_s,{}\n0,0\n1,1\n", "x".repeat(5000)),
    );
}

fn long_values(dir: &Path) {
    let values: Vec<String> = (0..200_000).map(|i| (1000 + i).to_string()).collect();
    let axes = format!(
        "[sweep]\nobjectives = [\"energy_wh_per_km\"]\naxes = [{{ path = \"glider.mass_kg\", values = [{}, 1000] }}]\n",
        values.join(", ")
    );
    write(
        dir,
        "car.toml",
        &format!(
            "{}{axes}",
            HRV.replace("@V", &root().join("vehicles").display().to_string())
        ),
    );
}

/// 40 range axes of ten million values each (on 40 fields; they need not
/// be real fields, the size is checked first). Building their values
/// before checking the size took seconds per axis and gigabytes.
fn huge_grid(dir: &Path) {
    // Real numeric fields, each with 10⁷ values: the product overflows 2⁶⁴.
    let fields = [
        "glider.mass_kg",
        "glider.gvwr_kg",
        "glider.cda_m2",
        "glider.crr",
        "glider.air_density_kg_per_m3",
        "glider.wheel_radius_m",
        "glider.gravity_mps2",
        "glider.rotating_mass_factor",
        "extra_mass_kg",
        "engine.idle_rpm",
    ];
    let axes: Vec<String> = fields
        .iter()
        .map(|path| format!("{{ path = \"{path}\", from = 0.0, to = 999999.8, step = 0.1 }}"))
        .collect();
    let sweep = format!(
        "[sweep]\nobjectives = [\"energy_wh_per_km\"]\naxes = [{}]\n",
        axes.join(", ")
    );
    write(dir, "car.toml", &format!("{HRV}{sweep}"));
}

/// A real two-design shard output in `dir/name`.
fn shard(dir: &Path, name: &str) {
    let axes = "[sweep]\naxes = [{ path = \"transmission.final_drive\", values = [4.2, 4.7] }]\n";
    write(dir, "small.toml", &format!("{HRV}{axes}"));
    assert_ok(&pevsize(dir, &["sweep", "small.toml", "-o", name]));
}
