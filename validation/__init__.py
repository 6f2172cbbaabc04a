"""hydrosph.validation: laboratory datasets, error metrics, run metrics and study reports.

See validation/README.md for the datasets, the metric formulas, the lab_spec format and
the signatures of ``compute_run_metrics`` and ``build_report``.
"""

from .compare import (
    LabSpecError,
    check_lab_spec,
    compute_run_metrics,
    lab_series,
    simulated_series,
    write_run_metrics,
)
from .datasets import (
    LabDataError,
    data_roots,
    dataset_dir,
    load,
    load_koshizuka_oka1996,
    load_lobovsky2014_digitized,
    load_lobovsky2014_sensor2,
    load_martin_moyce1952,
    load_spheric2,
    load_usace_runup,
)
from .metrics import TimeOverlapError
from .report import ReportError, build_report

__all__ = [
    "LabDataError",
    "LabSpecError",
    "ReportError",
    "TimeOverlapError",
    "build_report",
    "check_lab_spec",
    "compute_run_metrics",
    "data_roots",
    "dataset_dir",
    "lab_series",
    "load",
    "load_koshizuka_oka1996",
    "load_lobovsky2014_digitized",
    "load_lobovsky2014_sensor2",
    "load_martin_moyce1952",
    "load_spheric2",
    "load_usace_runup",
    "simulated_series",
    "write_run_metrics",
]
