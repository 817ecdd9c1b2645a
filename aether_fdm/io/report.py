"""The printed summaries of the commands: the document's mission success indicators and the
lines each command adds (endurance, the operator's rule, truths, replanning, the 6-DoF, MAVLink).
Every function returns text; the commands print it."""

import math


def _ok(flag):
    return "OK  " if flag else "FAIL"


def summary_table(scenario, metrics):
    """The document's mission success indicators, as lines of text."""
    m, st = metrics, scenario.station
    t_min = m["min_soc_time_h"]
    stall_note = "penalised" if scenario.cost.stall_penalty else "not penalised"
    return "\n".join(
        [
            "Mission success indicators",
            f"  Battery          {_ok(m['battery_ok'])}  min SoC {m['min_soc_pct']:.1f} % at "
            f"{int(t_min) % 24:02d}:{int(round(60 * (t_min % 1))) % 60:02d} (day {int(t_min // 24) + 1}), "
            f"final {m['final_soc_pct']:.1f} % (floor {100 * scenario.battery.min_soc:g} %)",
            f"  Altitude         {_ok(m['altitude_ok'])}  {m['altitude_min_m'] / 1000:.2f} - "
            f"{m['altitude_max_m'] / 1000:.2f} km "
            f"(band {st.altitude_min_m / 1000:g} - {st.altitude_max_m / 1000:g} km), "
            f"{m['altitude_violation_s']:.0f} s outside by more than 1 m",
            f"  Station-keeping  {_ok(m['station_ok'])}  avg {m['avg_distance_km']:.2f} km, max "
            f"{m['max_distance_km']:.2f} km, "
            f"TWR50 {m['time_in_station_pct']:.1f} % (radius {st.radius_m / 1000:g} km)",
            f"  Stall                  {m['stall_time_pct']:.1f} % of the time above CL_max "
            f"{scenario.airframe.cl_max:g} "
            f"(max CL {m['max_cl']:.2f}, {stall_note})",
            f"  Energy                 solar {m['solar_energy_kwh']:.2f} kWh, consumed "
            f"{m['consumed_energy_kwh']:.2f} kWh, "
            f"curtailed {m['curtailed_energy_kwh']:.2f} kWh, ledger error {m['energy_ledger_error_pct']:.1e} %",
            f"  Total energy           {m['initial_total_energy_kwh']:.2f} -> {m['final_total_energy_kwh']:.2f} kWh "
            f"(battery plus height above the floor; height {m['final_potential_energy_kwh']:.2f} kWh at the end)",
            f"  Cost                   {m['cost']:.6g}"
            + ("" if math.isfinite(m["cost"]) else " (not finite)")
            + (
                f" (a {m['duration_h']:g} h flight: without the periodic day's penalty)"
                if m.get("cost_partial_day")
                else ""
            ),
        ]
    )


def endurance_line(metrics, days):
    """The summary's line of a flight's days: endurance, the failure, the worst day."""
    f = metrics["failure"]
    ended = f"{f['kind']} failure at {f['time_h']:.2f} h: {f['detail']}" if f else "no failure"
    worst = min(days, key=lambda d: d["min_soc_pct"]) if days else None
    low = f", lowest SoC {worst['min_soc_pct']:.1f} % on day {worst['day']}" if worst and len(days) > 1 else ""
    return f"  Endurance              {metrics['endurance_days']:.2f} days, {ended}{low}"


def rule_line(rule):
    """The summary's line of the better operator's rule on the same weather
    (``evaluation.rule_report``) and what the plan gained over it."""
    g = rule["gain"]
    return (
        f"  Operator's rule        {rule['controller']} ({rule['model']}, same weather): min SoC "
        f"{rule['min_soc_pct']:.1f} % (this {g['min_soc_pct']:+.2f} pp), total energy at the end "
        f"{rule['final_total_energy_kwh']:.2f} kWh (this {g['final_total_energy_kwh']:+.2f}), avg distance "
        f"{rule['avg_distance_km']:.2f} km"
    )


def collocation_lines(collocation):
    """The report's lines of ``optimize --method collocation`` (metrics.json's ``collocation``):
    each start's local optimum, its own and as flown by the kinematic model, and the swarm's gap."""
    lines = []
    for s in collocation["starts"]:
        head = f"  Collocation from {s['start']:<8s} IPOPT {s['status']}, {s['iterations']} it., {s['wall_s']:.0f} s"
        if "flown_min_soc_pct" in s:
            head += (
                f": min SoC {s['min_soc_pct']:.2f} % (flown {s['flown_min_soc_pct']:.2f} %), total energy at the end "
                f"{s['final_total_energy_pp']:.2f} pp (flown {s['flown_final_total_energy_kwh']:.2f} kWh)"
            )
        lines.append(head)
    if collocation["feasible"]:
        lines.append(
            f"  Swarm's gap            the collocation (a local optimum, not a bound) from {collocation['best_start']} "
            f"flies {collocation['swarm_gap_min_soc_pp']:+.2f} pp of min SoC, "
            f"{collocation['swarm_gap_final_total_energy_kwh']:+.2f} kWh at the end; best.json is the "
            f"{collocation['written']}'s plan"
        )
    else:
        lines.append("  Collocation found no feasible trajectory from any start: best.json is the swarm's plan")
    return lines


def distribution_line(label, summary):
    """One line of a truths/members distribution (median / p10 / worst)."""
    d = summary

    def triple(key, fmt):
        v = d[key]
        return f"{v['median']:{fmt}} / {v['p10']:{fmt}} / {v['worst']:{fmt}}"

    return (
        f"  {label:<16s} {d['count']} flights, median / p10 / worst: TWR50 {triple('time_in_station_pct', '.1f')} %, "
        f"avg distance {triple('avg_distance_km', '.2f')} km, min SoC {triple('min_soc_pct', '.1f')} %, "
        f"survived {d['survived_pct']:.0f} %"
    )


def evaluation_lines(scenario, members, truths):
    """The summary's lines (a list) of the members' spread and the held-out truths (Evaluations or None)."""
    lines = []
    if members:
        lines.append(distribution_line("Members", members.summary()))
    if truths and not scenario.weather.has_error:
        lines.append(
            "  Held-out truths        none differ: this scenario has no forecast-error model (truth = forecast)"
        )
    elif truths:
        lines.append(distribution_line("Held-out truths", truths.summary()))
    return lines


def mavlink_summary(report, tlog_label="flight.tlog"):
    """The MAVLink report as text lines (tlog, then every live output and the inbound counts)."""
    t = report["tlog"]
    lines = [f"  MAVLink                {tlog_label} {t['packets']} packets, {t['bytes'] / 1e6:.2f} MB"]
    for o in report.get("outputs", ()):
        lines.append(
            f"  {o['url']:<22} {o['packets_sent']} packets sent, {o['send_errors']} send errors, "
            f"{o['send_dropped']} dropped" + (f" (last error: {o['last_error']})" if o["last_error"] else "")
        )
    if "outputs" in report:
        r = report["inbound_rejected"]
        lines.append(
            f"  {'inbound':<22} {report['inbound_accepted']} accepted, {sum(r.values())} rejected "
            f"({r['unsigned']} unsigned, {r['bad_signature']} bad signature, {r['malformed']} malformed); "
            f"{report['replies_sent']} replies" + (", signed" if report["signing"] else "")
        )
    return "\n".join(lines)


def verdict_table(result):
    """The verdict as lines of text."""
    lines = [f"{'check':<18s} {'kinematic':>10s} {'6-DoF':>10s} {'difference':>11s} {'limit':>9s}  verdict"]
    for r in result["checks"]:
        if r["difference"] is None:
            flown = "yes" if r["fdm"] else ("cut short" if r.get("cut_short") and r["ok"] else "LOST")
            lines.append(
                f"{r['check']:<18s} {'yes':>10s} {flown:>10s} {'':>11s} {r['limit']:>9s}  "
                f"{'PASS' if r['ok'] else 'FAIL'}"
            )
        else:
            unit = r["limit"].split()[-1]
            lines.append(
                f"{r['check']:<18s} {r['kinematic']:>10.2f} {r['fdm']:>10.2f} {r['difference']:>+9.2f} {unit:<2s}"
                f"{r['limit']:>9s}  {'PASS' if r['ok'] else 'FAIL'}"
            )
    if result.get("cut_short"):
        cut = next(r["cut_short"] for r in result["checks"] if r.get("cut_short"))
        lines.append(f"cut short by a signal after {cut}: both models compared over the span flown; no verdict")
    else:
        lines.append("survives 6-DoF: " + ("YES" if result["flyable"] else "NO"))
    return lines


def replanning_line(rep, total=False):
    """The line of metrics.json's "replanning" object (``metrics.replanning_report``); with
    ``total`` also the time all steps took."""
    return (
        f"  Replanning             {rep['plans']} plans every {rep['every_h']:g} h over {rep['horizon_h']:g} h "
        f"({rep['failed']} failed, kept the last plan; {rep['kept']} times the plan still held), "
        f"{rep['wall_s_median']:.2f} s median per step" + (f", {rep['wall_s_total']:.1f} s in all" if total else "")
    )


def forecast_line(f):
    """The line of what the plan did on its forecast (a flight in a truth that differs)."""
    return (
        f"  Planned (forecast)     avg {f['avg_distance_km']:.2f} km, max {f['max_distance_km']:.2f} km, "
        f"TWR50 {f['time_in_station_pct']:.1f} %, min SoC {f['min_soc_pct']:.1f} %"
    )


def expected_line(e, truth_seed):
    """The line of a 6-DoF flight's ``expected`` object: planned / kinematic / 6-DoF in its truth."""

    def trio(key, fmt):
        return " / ".join(f"{e[key][w]:{fmt}}" for w in ("planned", "kinematic_truth", "fdm_truth"))

    return (
        f"  Expected vs flown      truth {truth_seed}, planned / kinematic / 6-DoF: "
        f"TWR50 {trio('time_in_station_pct', '.1f')} %, avg distance {trio('avg_distance_km', '.2f')} km, "
        f"min SoC {trio('min_soc_pct', '.1f')} %"
    )


def energy_by_cause_line(e):
    """The 6-DoF minus kinematic energy by cause (compare.json's energy_by_cause_wh), one line."""
    causes = ", ".join(f"{k.replace('_', ' ')} {e[k] / 1000:+.2f}" for k in e if k != "total")
    return f"  6-DoF - kinematic      consumed {e['total'] / 1000:+.2f} kWh: {causes}"


def sixdof_lines(extra, report):
    """The lines of a 6-DoF flight's own metrics (``extra``: ``flight.fdm_metrics``) and its
    comparison with the kinematic replay (``report``: compare.json)."""
    m = report["metrics"]
    lines = [
        f"  6-DoF                  min airspeed margin over stall {extra['min_airspeed_margin_pct']:.1f} %, "
        f"max bank {extra['max_bank_deg']:.1f} deg, {extra['stall_events']} stall events; "
        f"stall protection {extra['stall_protection_pct']:.0f} %, power limit "
        f"{extra['power_limit_pct']:.0f} % of the time",
        f"  vs kinematic           avg distance {m['avg_distance_km']['fdm']:.2f} vs "
        f"{m['avg_distance_km']['kinematic']:.2f} km, "
        f"TWR50 {m['time_in_station_pct']['fdm']:.1f} vs {m['time_in_station_pct']['kinematic']:.1f} %, "
        f"min SoC {m['min_soc_pct']['fdm']:.1f} vs {m['min_soc_pct']['kinematic']:.1f} %, "
        f"separation max {report['differences']['separation_km']['max_abs']:.1f} km",
    ]
    if "energy_by_cause_wh" in report:
        lines.append(energy_by_cause_line(report["energy_by_cause_wh"]))
    for seg in report["stall_protected_segments"]:
        lines.append(
            f"  segment {seg['segment']:2d}: commanded airspeed below the stall floor for "
            f"{seg['stall_protection_pct']:.0f} % of it (stall protection held the floor)"
        )
    lines += [f"  LOST at {e['time_h']:.3f} h: {e['detail']}" for e in extra["events"] if e["ends_flight"]]
    return lines
