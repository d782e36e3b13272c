"""The seat model's identifier for seat_analysis (entry point group
``seat_analysis.identifiers``): K1 and C1 fitted to a running record with the calibration
code of ``calibrate --bag`` (calibration.table_from_record, fit_table).
"""

from __future__ import annotations

import numpy as np

from . import calibration
from .params import PARAM_SPECS, params_from_mapping

FREE = ("K1", "C1")
EXTRA_STARTS = 2  # Latin-hypercube starts besides the baseline seat's own values


def _seat(values: dict):
    """The seat of a mapping (keys that are not seat parameters, e.g. node settings, left out)."""
    return params_from_mapping({k: v for k, v in values.items() if k in PARAM_SPECS})


class ModelIdentifier:
    """Fits FREE of a seat (the other parameters as given) to a record's transmissibility."""

    def identify(self, record, seat: dict, settings: dict) -> dict:
        base = _seat(seat)
        table = calibration.table_from_record(record, settings, "running record")
        result = calibration.fit_table(table, base, list(FREE), starts=EXTRA_STARTS, from_base=True)
        return {
            "estimate": {k: float(getattr(result.params, k)) for k in FREE},
            "seat": result.params.to_dict(),
            "fit": {
                "free": list(FREE),
                "bins": int(table.frequency_hz.size),
                "mean_pct": result.mean_error_pct,
                "max_pct": result.max_error_pct,
                "on_bound": result.on_bound,
            },
        }

    def response(self, record, seat: dict) -> np.ndarray:
        return calibration.simulate_record(_seat(seat), record)
