//! Sweep throughput (designs/s) on a rayon pool of 1 and of 2 threads, for
//! fixed sub-grids of the shipped sweeps: the HR-V (8 displacements × 11
//! final drives = 88 designs) and the
//! PHEV (2 engines × 2 motors × 3 packs = 12 designs; a PHEV design costs
//! about 40 HR-V designs: CD passes and SOC-balanced CS runs).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use pevsize::config;
use pevsize::sweep::{Shard, Sweep};

/// The HR-V sub-grid: overrides of the shipped `[sweep] axes`.
const HRV_SUB_GRID: &str = r#"axes = [
  { path = "engine.displacement_l", from = 1.0, to = 2.4, step = 0.2 },
  { path = "transmission.final_drive", from = 3.5, to = 8.5, step = 0.5 },
]"#;

/// The PHEV sub-grid.
const PHEV_SUB_GRID: &str = r#"axes = [
  { path = "engine.displacement_l", values = [1.2, 1.6] },
  { path = "motor.power_scale", values = [0.8, 1.2] },
  { path = "battery.parallel", values = [1, 2, 3] },
]"#;

/// (name, vehicle file, `[sweep]` overrides).
const SUB_GRIDS: [(&str, &str, &str); 2] = [
    ("hrv", "hrv.toml", HRV_SUB_GRID),
    ("phev", "phev.toml", PHEV_SUB_GRID),
];

fn sub_grid(file: &str, overrides: &str) -> Sweep {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(file);
    let mut table = config::load_table(&path).unwrap();
    let mut sweep = toml::Table::new();
    sweep.insert(
        "sweep".into(),
        toml::Value::Table(overrides.parse().unwrap()),
    );
    config::merge_into(&mut table, sweep);
    Sweep::from_table(file, table).unwrap()
}

fn sweep_throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    for (name, file, overrides) in SUB_GRIDS {
        let sweep = sub_grid(file, overrides);
        group.throughput(Throughput::Elements(sweep.grid.size()));
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            group.bench_function(format!("{name}_{threads}_threads"), |b| {
                b.iter(|| pool.install(|| sweep.run(Shard::WHOLE, &(), None).unwrap().front.len()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, sweep_throughput);
criterion_main!(benches);
