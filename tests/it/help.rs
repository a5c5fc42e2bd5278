//! `--help` lists the values every option with a fixed set of values takes.

use crate::common::{assert_ok, pevsize, root};

/// The long help of `pevsize <args> --help`, option by option: each
/// option's line with the lines up to the next option.
fn options(args: &[&str]) -> Vec<(String, String)> {
    let mut full: Vec<&str> = args.to_vec();
    full.push("--help");
    let out = pevsize(&root(), &full);
    assert_ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let mut found: Vec<(String, String)> = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim_start();
        let name = trimmed
            .trim_start_matches("-o, ")
            .split([' ', '<'])
            .next()
            .filter(|w| w.starts_with("--"));
        match (name, found.last_mut()) {
            (Some(name), _) => found.push((name.to_string(), line.to_string())),
            (None, Some((_, help))) => {
                help.push('\n');
                help.push_str(line);
            }
            (None, None) => {}
        }
    }
    found
}

#[test]
fn every_option_with_a_fixed_set_of_values_lists_them() {
    let cycles = pevsize::StandardCycle::ALL.map(|c| c.name());
    let formats = ["table", "csv", "json"];
    let presets = pevsize::procedure::PRESETS;
    let cases: [(&[&str], &str, &[&str]); 14] = [
        (&["wheels"], "--scheme", &["midpoint", "backward"]),
        (&["wheels"], "--format", &formats),
        (&["cycles"], "--format", &formats),
        (&["simulate"], "--format", &formats),
        (&["simulate"], "--strategy", &["ecms", "thermostat"]),
        (&["simulate"], "--cycle", &cycles),
        (&["simulate"], "--procedure", &presets),
        (&["sweep"], "--procedure", &presets),
        (&["sweep"], "--shard", &["K/N", "auto"]),
        (&["plot", "map"], "--cycle", &cycles),
        (
            &["plot", "front"],
            "--x",
            &["energy_wh_per_km", "engine.displacement_l"],
        ),
        (&["fit", "engine"], "--format", &formats),
        (&["fit", "motor"], "--format", &formats),
        (&["fit", "coastdown"], "--format", &formats),
    ];
    for (command, option, values) in cases {
        let help = options(command);
        let (_, text) = help
            .iter()
            .find(|(name, _)| name == option)
            .unwrap_or_else(|| panic!("pevsize {command:?} --help has no {option}: {help:?}"));
        for value in values {
            assert!(
                text.contains(value),
                "pevsize {command:?} {option}: no `{value}` in\n{text}"
            );
        }
    }
}

#[test]
fn a_value_outside_the_set_is_a_one_line_error_listing_the_set() {
    let message = crate::common::pevsize_error(&root(), &["wheels", "--scheme", "forward"]);
    assert!(
        message.contains("[possible values: midpoint, backward]"),
        "{message}"
    );
}
