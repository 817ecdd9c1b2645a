"""Campaigns: hundreds to thousands of flights on Dask, and their distributions.

A campaign is the product of the axes of a spec (``spec``): scenario, latitude, day of
year, the optimiser's seed, weather situations (``wind_seed``), truths (``truth_seed``),
controller (nominal, robust, replanning), model (kinematic, 6dof) and any scenario
parameter by its dotted name. Each case is planned and flown by one task (``cases.run_case``)
on a Dask cluster (``runner``: a local cluster of single-threaded worker processes by
default, any cluster by address); every finished case is a row of the campaign's
``results.parquet`` (``results``), and a rerun resumes. ``report`` draws the summary table
and the figures from that table alone. ``python -m aether_fdm.campaign`` is the command.
"""

from .cases import build_scenario, run_case
from .report import write_report
from .results import read_results
from .runner import dask_client, run_campaign
from .spec import SUITES, Spec, load_spec, shipped_specs, spec_from_dict

__all__ = [
    "SUITES",
    "Spec",
    "build_scenario",
    "dask_client",
    "load_spec",
    "read_results",
    "run_campaign",
    "run_case",
    "shipped_specs",
    "spec_from_dict",
    "write_report",
]
