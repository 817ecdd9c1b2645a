"""A zephyr-class day through the pack and the panels: what tilting panels and the pack change.

Plans the scenario's day (seed 0), then flies the plan in both models twice, with the panels
tilting with the aircraft (the scenario's default: the commanded flight-path angle and
heading in the kinematic model, the real roll, pitch and heading in 6-DoF) and with level
panels, and prints each day's harvest, the pack's losses, the ledger error and the pack's
voltage range; draws the pack's voltage and current over the day (``--figure``).

    python scripts/energy_day.py --figure docs/fig8_pack_day.png
"""

import argparse
from dataclasses import replace

import numpy as np

import aether_fdm as ae
from aether_fdm.evaluation.metrics import energy_ledger
from aether_fdm.physics.battery import open_circuit_voltage_v
from aether_fdm.sixdof.flight import fly_schedule


def day(scenario, schedule, six_dof):
    traj = fly_schedule(scenario, schedule).trajectory if six_dof else ae.simulate_schedule(scenario, schedule)
    m = ae.compute_metrics(scenario, traj)
    return traj, m, energy_ledger(traj)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="zephyr-class")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--figure", default=None)
    args = p.parse_args()
    sc = ae.load_scenario(args.scenario)
    level = replace(sc, sun=sc.sun._replace(tilting=False))
    plan = ae.optimize_schedule(sc, seed=args.seed)
    rows = {}
    for model, six in (("kinematic", False), ("6-DoF", True)):
        for panels, s in (("tilting", sc), ("level", level)):
            rows[(model, panels)] = day(s, plan.schedule, six)
    print(f"{sc.name}: {sc.battery.cells_series}s pack, {sc.battery.resistance_ohm * 1000:.2f} mohm, "
          f"{sc.battery.capacity_wh / 1000:.2f} kWh usable "
          f"({100 * sc.battery.usable_fraction:g} % of the cells')")  # fmt: skip
    print(f"{'model':<10} {'panels':<8} {'harvest kWh':>11} {'consumed':>9} {'losses':>7} {'min SoC %':>9} "
          f"{'ledger err %':>12} {'V min-max':>14}")  # fmt: skip
    for (model, panels), (traj, m, led) in rows.items():
        v = traj.pack_voltage_v
        print(f"{model:<10} {panels:<8} {led['solar'] / 1000:11.2f} {led['consumed'] / 1000:9.2f} "
              f"{led['losses'] / 1000:7.3f} {m['min_soc_pct']:9.2f} {m['energy_ledger_error_pct']:12.1e} "
              f"{np.nanmin(v):6.1f}-{np.nanmax(v):5.1f} V")  # fmt: skip
    for model in ("kinematic", "6-DoF"):
        t, lv = rows[(model, "tilting")][2]["solar"], rows[(model, "level")][2]["solar"]
        print(f"{model}: tilting panels harvest {100 * (t / lv - 1):+.2f} % against level panels")
    if args.figure:
        from matplotlib.figure import Figure

        from aether_fdm.io.figures import save_figure

        fig = Figure(figsize=(11, 6), dpi=110, layout="constrained")
        ax_v, ax_i = fig.subplots(2, 1, sharex=True)
        for (model, panels), (traj, _, _) in rows.items():
            if panels != "tilting":
                continue
            ax_v.plot(traj.time_h, traj.pack_voltage_v, lw=1.2, label=model)
            ax_i.plot(traj.time_h, traj.pack_current_a, lw=1.0, label=model)
        ocv = [open_circuit_voltage_v(sc.battery, s) for s in rows[("kinematic", "tilting")][0].soc]
        ax_v.plot(rows[("kinematic", "tilting")][0].time_h, ocv, "k:", lw=1, label="open-circuit (kinematic SoC)")
        ax_v.set_ylabel("Pack voltage [V]")
        ax_i.set_ylabel("Pack current [A] (+ discharging)")
        ax_i.set_xlabel("Time [h from local midnight]")
        for ax in (ax_v, ax_i):
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle(f"{sc.name}: the pack over a day ({sc.battery.cells_series}s NMC, tilting panels)")
        save_figure(fig, args.figure)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
