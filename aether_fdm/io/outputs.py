"""A command's run folder: trajectory.csv, metrics.json, the command's other files and its
figures, written atomically into one output folder (``files.OutputDir``)."""

import io

import numpy as np

from ..planning.trajectory import csv_columns
from .files import OutputDir, check_output_dir, json_text


def trajectory_table(traj, every=1):
    """(header, (rows, C) array) of trajectory.csv, in the units its header names
    (``trajectory.csv_columns``); every ``every``-th row and the last."""
    columns = csv_columns(traj.channels)
    rows = np.unique(np.append(np.arange(0, traj.data.shape[0], every), traj.data.shape[0] - 1))
    cols = []
    for _, channels, scale in columns:
        if len(channels) == 2:
            cols.append(np.hypot(getattr(traj, channels[0]), getattr(traj, channels[1]))[rows] * scale)
        else:
            cols.append(getattr(traj, channels[0])[rows] * scale)
    return [c[0] for c in columns], np.column_stack(cols)


def trajectory_csv_text(traj, every=1):
    header, table = trajectory_table(traj, every)
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    np.savetxt(buf, table, delimiter=",", fmt="%.10g")
    return buf.getvalue()


def write_outputs(
    out_dir,
    force,
    files,
    scenario,
    traj,
    metrics,
    plan=None,
    schedule=None,
    figures=True,
    extra_figures=None,
    csv_every=1,
    expected=None,
    output=None,
):
    """Write ``files`` {name: text}, trajectory.csv, metrics.json and the figures atomically.
    ``extra_figures()`` returns more {name: figure or its maker} when figures are drawn. ``expected`` is
    what the command's first check_output_dir saw in ``out_dir``: --force replaces that run,
    and the write fails if another run wrote there since. ``output``: an OutputDir the
    command opened already (files streamed into it while it ran), committed here."""
    figs = {}
    if figures:
        from .figures import figure_makers  # matplotlib only when figures are drawn

        figs = figure_makers(scenario, traj, metrics, plan=plan, schedule=schedule)
        if extra_figures is not None:
            figs.update(extra_figures())
    names = list(files) + ["trajectory.csv", "metrics.json"]
    if output is None:
        checked = check_output_dir(out_dir, names + list(figs), force)
        output = OutputDir(out_dir, checked if expected is None else expected)
    with output as out:

        def write_files():
            for name, text in files.items():
                out.write(name, text)
            out.write("trajectory.csv", trajectory_csv_text(traj, csv_every))
            out.write("metrics.json", json_text(metrics))

        if figs:
            from .figures import save_figures

            save_figures(figs, out.file, meanwhile=write_files)
        else:
            write_files()
        return out.commit()
