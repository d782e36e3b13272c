"""The seat's condition against its baseline: shifts of resonance frequency, damping ratio and
peak TR, identified K1 and C1, and the named findings (docs/analysis.md, "Seat condition").
"""

from __future__ import annotations

import math

from seat_common.jsonable import finite_or_none

from . import plugins
from .baseline import IDENTIFIED, RESPONSE_KEYS, Baseline
from .record import Record, not_ready, response_of, spectrum_of

# response key -> (JSON key of its change, limit setting, finding)
CHANGES = {
    "resonance_frequency_hz": (
        "resonance_shift_pct",
        "resonance_shift_limit_pct",
        "resonance frequency shifted",
    ),
    "damping_ratio": ("damping_change_pct", "damping_change_limit_pct", "damping ratio changed"),
    "peak_transmissibility": (
        "peak_change_pct",
        "peak_change_limit_pct",
        "peak transmissibility changed",
    ),
}
# parameter -> (limit setting, named finding when it dropped that far)
WEAR = {
    "C1": ("damper_worn_pct", "damper worn"),
    "K1": ("air_spring_leak_pct", "air spring leaking"),
}


def change_pct(value: float, reference: float) -> float:
    """100 (value / reference - 1); NaN when either is unknown."""
    if not (math.isfinite(value) and math.isfinite(reference) and reference != 0):
        return math.nan
    return 100.0 * (value / reference - 1.0)


def identify(record: Record | None, baseline: Baseline, settings: dict, why: str = "") -> dict:
    """{"estimate", "seat", "fit", "response"} of the installed identifier, or {"error": why
    not}. "response": the baseline seat's model response under the record's own floor (the
    reference of the shifts: the input's influence on the estimates cancels).
    """
    if record is None:
        return {"error": f"identification not available: {why}"}
    if baseline.seat is None:
        return {
            "error": "identification not available: the baseline names no seat model (make it "
            "with analyze_bag HEALTHY_BAG --baseline SEAT.yaml, or give the seat YAML)"
        }
    why = not_ready(record, settings)
    if why:
        return {"error": f"identification not available yet: {why}"}
    identifier, why = plugins.load(settings.get("identifier", ""))
    if identifier is None:
        return {"error": why}
    try:
        out = dict(identifier.identify(record, dict(baseline.seat), settings))
        seat = identifier.response(record, dict(baseline.seat))
        model = response_of(spectrum_of(record, seat, settings), settings)
        out["response"] = {k: getattr(model, k) for k in RESPONSE_KEYS}
    except ValueError as exc:
        return {"error": f"identification failed: {' '.join(str(exc).split())}"}
    return out


def condition(result, baseline: Baseline, identified: dict, settings: dict) -> dict:
    """The analyze_bag JSON's `condition` object of a result (AnalysisResult) against a
    baseline, with `identified` from :func:`identify`.
    """
    reference = dict(baseline.response)
    if "response" in identified:
        reference = identified["response"]
    findings, out = [], {}
    for key, (name, limit, finding) in CHANGES.items():
        value, ref = getattr(result, key), reference.get(key, math.nan)
        pct = out[name] = change_pct(value, ref)
        if abs(pct) >= settings[limit]:
            findings.append(f"{finding} {pct:+.1f} % ({value:.4g} against {ref:.4g})")
    estimate = identified.get("estimate") or {}
    changes = {}
    for param in IDENTIFIED:
        pct = changes[param] = change_pct(
            estimate.get(param, math.nan), baseline.reference.get(param, math.nan)
        )
        limit, finding = WEAR[param]
        if pct <= -settings[limit]:
            findings.append(
                f"{finding}: {param} {pct:+.1f} % ({estimate[param]:.4g} against "
                f"{baseline.reference[param]:.4g})"
            )
    unknown = [k for k in CHANGES if not math.isfinite(reference.get(k, math.nan))]
    doc = {
        "status": "WARN" if findings else "OK",
        "findings": findings,
        **{k: finite_or_none(v) for k, v in out.items()},
        "estimate": {k: finite_or_none(estimate.get(k, math.nan)) for k in IDENTIFIED},
        "change_pct": {k: finite_or_none(v) for k, v in changes.items()},
        "baseline": {
            "source": baseline.source,
            "kind": baseline.kind,
            "response_from": "model" if "response" in identified else "measured",
            **{k: finite_or_none(reference.get(k, math.nan)) for k in RESPONSE_KEYS},
            **{k: finite_or_none(baseline.reference.get(k, math.nan)) for k in IDENTIFIED},
            "measured": {k: finite_or_none(v) for k, v in baseline.response.items()},
        },
        "identification": identified.get("error", "ok"),
        "seat": identified.get("seat"),
        "fit": identified.get("fit"),
    }
    if unknown:
        doc["notes"] = [f"baseline has no {', '.join(unknown)}"]
    return doc


def safe_condition(result, record: Record | None, baseline: Baseline, settings: dict) -> dict:
    """The condition JSON of a result and its record, identified here (the analyzer's worker
    thread; never raises: a failure is a doubtful condition).
    """
    try:
        return condition(result, baseline, identify(record, baseline, settings), settings)
    except Exception as exc:  # a core bug: report it as a doubtful condition
        why = " ".join(str(exc).split()) or type(exc).__name__
        return condition(result, baseline, {"error": f"assessment failed: {why}"}, settings)
