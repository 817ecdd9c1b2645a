"""Both models on one schedule: the 6-DoF flight, its kinematic replay, their comparison and
the verdict (does the schedule survive 6-DoF?). Used by ``fly`` and ``validate``."""

from dataclasses import dataclass

from ..evaluation.metrics import compute_metrics
from ..planning.control import ScheduleCommands, fly_replanned
from ..planning.kinematics import simulate_schedule
from .compare import compare_days, compare_flights, verdict
from .flight import fdm_metrics, fly


@dataclass(frozen=True)
class Validation:
    flight: object  # FlightResult
    metrics: dict  # kinematic-model metrics of the 6-DoF record
    fdm_metrics: dict  # 6-DoF-only metrics
    kinematic: object  # Trajectory of the kinematic replay
    kinematic_metrics: dict
    report: dict  # compare.json, with the verdict under "verdict"
    series: dict  # aligned time series for the comparison figure


def validate_schedule(
    scenario,
    schedule,
    hours=None,
    rate_hz=None,
    closed_loop=None,
    seed=0,
    turbulence=0,
    progress=None,
    on_tick=None,
    kinematic=None,
    finish=None,
    wind=None,
    replanner=None,
    record_s=None,
    stop_at_failure=False,
):
    """Fly ``schedule`` in 6-DoF and in the kinematic model over the same horizon and compare.

    Both fly in ``wind`` (default: the scenario's forecast; a truth for a flight in weather
    the planner did not see). ``kinematic`` is the replay when the caller has it already;
    ``finish(flight)`` runs right after the 6-DoF flight (telemetry closes its log there).
    ``replanner()`` makes a fresh Replanner (``control``): each model then replans on its own
    flown state, and the two replanned flights are compared. A flight a signal cut short is
    compared with the kinematic replay of the span it flew, and the report says so.

    A long flight keeps a record row every ``record_s`` seconds (default: every guidance
    tick); ``stop_at_failure`` ends it at its first ``endurance`` failure, and the replay
    is then the span it flew. The report's ``days`` compares the two day by day."""
    if replanner is None:
        commands = ScheduleCommands(schedule)
    else:
        commands = replanner()
    hours = schedule.duration_h if hours is None else hours
    record_every = 1
    if record_s is not None:
        record_every = max(1, int(round(record_s * scenario.fdm.guidance_rate_hz)))
    flight = fly(
        scenario,
        commands,
        hours=hours,
        rate_hz=rate_hz,
        closed_loop=closed_loop,
        seed=seed,
        turbulence=turbulence,
        progress=progress,
        on_tick=on_tick,
        wind=wind,
        record_every=record_every,
        stop_at_failure=stop_at_failure,
    )
    if finish is not None:
        finish(flight)
    traj = flight.trajectory
    metrics = compute_metrics(scenario, traj)
    # an interrupted flight (or one a failure ended) is judged on what it flew: the replay over the same span
    cut_short = bool(flight.interrupted) or (stop_at_failure and flight.failure is not None and not flight.lost)
    span_h = flight.flown_h if cut_short else flight.planned_h
    if cut_short:
        kinematic = None
    if kinematic is None and replanner is not None:
        kinematic = fly_replanned(scenario, replanner(), wind=wind, hours=span_h, closed_loop=traj.closed_loop)
    elif kinematic is None:
        kinematic = simulate_schedule(scenario, schedule, closed_loop=traj.closed_loop, hours=span_h, wind=wind)
    kin_metrics = compute_metrics(scenario, kinematic)
    report, series = compare_flights(scenario, kinematic, flight, kin_metrics, metrics)
    report["interrupted"] = flight.interrupted or None
    report["compared_h"] = span_h
    report["verdict"] = verdict(report)
    report["days"] = compare_days(scenario, kinematic, traj)
    return Validation(flight, metrics, fdm_metrics(scenario, flight), kinematic, kin_metrics, report, series)
