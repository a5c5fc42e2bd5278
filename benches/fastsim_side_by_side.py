#!/usr/bin/env python3
"""pevsize's design points beside NREL FASTSim's simulations, in one run.

Times, on this machine and in the same run (the machine's speed drifts; the
ratios are what count):

* pevsize: `cargo bench --bench design_table` (one thread, best of 7
  rounds): the HR-V, BEV 6:1 and PHEV design points (EcoCAR 4-cycle,
  wide-open throttle, top speed, grade; the BEV's range test; the PHEV's CD
  run, balanced CS run and UF weighting);
* FASTSim (`pip install fastsim==3.1.0`, its bundled vehicles, no state
  history saved): a conventional car over one UDDS (`2012_Ford_Fusion`), a
  BEV over one UDDS (`2022_Renault_Zoe_ZE50_R135`) and the Prius HEV's
  `run()` over one UDDS (`2016_TOYOTA_Prius_Two`, two SOC passes);

and prints each FASTSim time over the pevsize design point it is compared
with (issue goals: at least 10x for the conventional, 3x for the BEV and
2.5x for the hybrid). Needs Python 3.10+ with fastsim; run from the
repository root:

    python3 benches/fastsim_side_by_side.py
"""

import re
import subprocess
import sys
import time

ROUNDS = 5


def best_time_s(call, n):
    """Best time of one `call` over ROUNDS rounds of `n` calls, s."""
    best = float("inf")
    for _ in range(ROUNDS):
        start = time.perf_counter()
        for _ in range(n):
            call()
        best = min(best, (time.perf_counter() - start) / n)
    return best


def pevsize_times_us():
    """The design-point times of `design_table`, by row label, µs."""
    out = subprocess.run(
        ["cargo", "bench", "--bench", "design_table"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    times = {}
    for line in out.splitlines():
        m = re.match(r"^(\S.*?)\s{2,}([0-9.]+)\s+([0-9.]+)", line)
        if m:
            times[m.group(1).strip()] = float(m.group(2))
    return times


def fastsim_times_us():
    """FASTSim's UDDS simulations of its bundled cars, µs."""
    import fastsim as fsim

    udds = fsim.Cycle.from_resource("udds.csv")
    times = {}
    for label, resource, method in [
        ("conventional UDDS", "2012_Ford_Fusion.yaml", "run_once"),
        ("BEV UDDS", "2022_Renault_Zoe_ZE50_R135.yaml", "run_once"),
        ("Prius HEV run()", "2016_TOYOTA_Prius_Two.yaml", "run"),
    ]:
        vehicle = fsim.Vehicle.from_resource(resource)
        vehicle.set_save_interval(None)
        template = fsim.SimDrive(vehicle, udds)

        def simulate():
            getattr(template.copy(), method)()

        times[label] = best_time_s(simulate, 10) * 1e6
    return times


def main():
    try:
        import fastsim  # noqa: F401
    except ImportError:
        sys.exit("needs FASTSim: pip install fastsim==3.1.0")
    ours = pevsize_times_us()
    theirs = fastsim_times_us()
    print(f"fastsim {fastsim.__version__}; times in µs, one thread")
    print(f"{'pevsize design point':<28}{'µs':>10}  {'FASTSim':<20}{'µs':>10}{'ratio':>8}{'goal':>6}")
    for ours_label, theirs_label, goal in [
        ("HR-V (hrv.toml)", "conventional UDDS", 10.0),
        ("BEV 6:1 with range", "BEV UDDS", 3.0),
        ("PHEV CD + CS + UF", "Prius HEV run()", 2.5),
    ]:
        a, b = ours[ours_label], theirs[theirs_label]
        print(f"{ours_label:<28}{a:>10.1f}  {theirs_label:<20}{b:>10.1f}{b / a:>8.1f}{goal:>6.1f}")


if __name__ == "__main__":
    main()
