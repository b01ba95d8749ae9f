"""Station files: JSON in the format of ``stations/formats/STATION_FILE.md``.

Every problem in a file becomes one :class:`~stations.errors.StationFileError` whose message
names the file, the field path and the value, e.g.
``station.json: operations[3].zones[0]: unknown zone 'Z9'; zones are Z1, Z2``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from robots.provenance import atomic_output, provenance
from sigfit.errors import SigfitError
from sigfit.peak import PeakPower
from stations.errors import StationFileError, StationsError, field_name
from stations.formats.json_file import read_json
from stations.model.energy import (
    SIGNATURE_FORMS,
    Exp2Signature,
    PiecewiseSignature,
    PolynomialSignature,
    Signature,
)
from stations.model.power_mode import PowerMode
from stations.model.station import Operation, Station
from stations.model.stochastic import stochastic_from_dict
from stations.model.time_lag import TimeLag

TOP_FIELDS = ("name", "deadline_s", "gamma", "robots", "zones", "operations", "precedences")
OPTIONAL_TOP_FIELDS = (
    "cycle_time_s",
    "lags",
    "power_modes",
    "provenance",
    "description",
    "schema",
)
OPERATION_FIELDS = ("id", "robot", "kind", "d_min_s")
OPTIONAL_OPERATION_FIELDS = (
    "d_max_s",
    "signature",
    "zones",
    "stochastic",
    "mode_powers_w",
    "peak_power",
    "description",
)
SIGNATURE_FIELDS = {
    "exp2": ("form", "psi", "d_min_s", "d_max_s"),
    "polynomial": ("form", "terms", "d_min_s", "d_max_s"),
    "piecewise": ("form", "durations_s", "energies_j"),
}
LAG_FIELDS = ("from", "to", "length_s", "height")
MODE_FIELDS = ("name", "power_w", "min_idle_s")


def load_station(path: str | os.PathLike) -> Station:
    """Read and validate a station file.

    Raises:
        StationFileError: unreadable file, not UTF-8, invalid or too deeply nested JSON
            (with line and column), or an invalid field (with its path and value).
    """
    path = Path(path)
    return station_from_dict(read_json(path), source=str(path))


def station_from_dict(data: Any, source: str = "<station>") -> Station:
    """Build a :class:`Station` from the decoded JSON object of a station file."""

    def fail(msg: str) -> StationFileError:
        return StationFileError(f"{source}: {msg}")

    if not isinstance(data, Mapping):
        raise fail(f"top level: {type(data).__name__} is not a JSON object")
    for key in TOP_FIELDS:
        if key not in data:
            raise fail(f"{key}: missing (a station file needs {', '.join(TOP_FIELDS)})")
    for key in data:
        if key not in TOP_FIELDS and key not in OPTIONAL_TOP_FIELDS:
            allowed = ", ".join(TOP_FIELDS + OPTIONAL_TOP_FIELDS)
            raise fail(f"{field_name(key)}: unknown field (allowed: {allowed})")
    for key in ("robots", "zones", "operations", "precedences"):
        if not isinstance(data[key], list):
            raise fail(f"{key}: {_short(data[key])} is not a list")
    operations = []
    for k, raw in enumerate(data["operations"]):
        try:
            operations.append(_operation_from_dict(raw))
        except StationsError as e:
            raise fail(f"operations[{k}].{e}") from None
    lags = []
    for k, raw in enumerate(_list(data, "lags", fail)):
        try:
            lags.append(_lag_from_dict(raw))
        except StationsError as e:
            raise fail(f"lags[{k}].{e}") from None
    modes = data.get("power_modes") or {}
    if not isinstance(modes, Mapping):
        raise fail(f"power_modes: {_short(modes)} is not an object robot -> [modes]")
    power_modes = {}
    for robot, raw_modes in modes.items():
        if not isinstance(raw_modes, list):
            raise fail(f"power_modes.{field_name(robot)}: {_short(raw_modes)} is not a list")
        parsed = []
        for j, raw in enumerate(raw_modes):
            try:
                parsed.append(_mode_from_dict(raw))
            except StationsError as e:
                raise fail(f"power_modes.{field_name(robot)}[{j}].{e}") from None
        power_modes[robot] = tuple(parsed)
    try:
        return Station(
            name=data["name"],
            deadline_s=data["deadline_s"],
            gamma=data["gamma"],
            robots=tuple(data["robots"]),
            zones=tuple(data["zones"]),
            operations=tuple(operations),
            precedences=tuple(tuple(p) if isinstance(p, list) else p for p in data["precedences"]),
            cycle_time_s=data.get("cycle_time_s"),
            lags=tuple(lags),
            power_modes=power_modes,
        )
    except StationsError as e:
        raise fail(str(e)) from None


def _list(data: Mapping, key: str, fail: Callable[[str], StationFileError]) -> list:
    value = data.get(key) or []
    if not isinstance(value, list):
        raise fail(f"{key}: {_short(value)} is not a list")
    return value


def _fields(raw: Any, required: tuple[str, ...], what: str, optional: tuple[str, ...] = ()):
    if not isinstance(raw, Mapping):
        raise StationsError(f"{required[0]}: the {what} {_short(raw)} is not a JSON object")
    for key in required:
        if key not in raw:
            raise StationsError(f"{key}: missing (a {what} needs {', '.join(required)})")
    for key in raw:
        if key not in required + optional:
            raise StationsError(
                f"{field_name(key)}: unknown field (allowed: {', '.join(required + optional)})"
            )


def _lag_from_dict(raw: Any) -> TimeLag:
    _fields(raw, LAG_FIELDS, "lag")
    return TimeLag(raw["from"], raw["to"], raw["length_s"], raw["height"])


def _mode_from_dict(raw: Any) -> PowerMode:
    _fields(raw, MODE_FIELDS, "power mode")
    return PowerMode(raw["name"], raw["power_w"], raw["min_idle_s"])


def _optional_object(raw: Mapping, key: str, parse: Callable[[Any], Any]) -> Any:
    """``parse(raw[key])``, None when the field is absent or null; errors name ``key.``."""
    if raw.get(key) is None:
        return None
    try:
        return parse(raw[key])
    except StationsError as e:
        raise StationsError(f"{key}.{e}") from None


def _operation_from_dict(raw: Any) -> Operation:
    if not isinstance(raw, Mapping):
        # The caller prefixes "operations[k]."; a bare value has no field to name.
        raise StationsError(f"id: the operation {_short(raw)} is not a JSON object")
    for key in OPERATION_FIELDS:
        if key not in raw:
            raise StationsError(
                f"{key}: missing (an operation needs {', '.join(OPERATION_FIELDS)})"
            )
    for key in raw:
        if key not in OPERATION_FIELDS and key not in OPTIONAL_OPERATION_FIELDS:
            raise StationsError(
                f"{field_name(key)}: unknown field (allowed: "
                f"{', '.join(OPERATION_FIELDS + OPTIONAL_OPERATION_FIELDS)})"
            )
    signature = _optional_object(raw, "signature", _signature_from_dict)
    stochastic = _optional_object(raw, "stochastic", stochastic_from_dict)
    peak = _optional_object(raw, "peak_power", _peak_from_dict)
    zones = raw.get("zones", [])
    if not isinstance(zones, list):
        raise StationsError(f"zones: {_short(zones)} is not a list")
    mode_powers = raw.get("mode_powers_w")
    if mode_powers is not None and not isinstance(mode_powers, Mapping):
        raise StationsError(f"mode_powers_w: {_short(mode_powers)} is not an object mode -> W")
    return Operation(
        id=raw["id"],
        robot=raw["robot"],
        kind=raw["kind"],
        d_min_s=raw["d_min_s"],
        d_max_s=raw.get("d_max_s"),
        signature=signature,
        zones=tuple(zones),
        stochastic=stochastic,
        mode_powers_w=None if mode_powers is None else tuple(mode_powers.items()),
        peak_power=peak,
    )


def _peak_from_dict(raw: Any) -> PeakPower:
    if not isinstance(raw, Mapping):
        raise StationsError(f"coefficients_w: {_short(raw)} is not an object")
    try:
        return PeakPower.from_dict(raw)
    except SigfitError as e:
        raise StationsError(str(e).removeprefix("peak power: ")) from None


def _signature_from_dict(raw: Any) -> Signature:
    if not isinstance(raw, Mapping):
        raise StationsError(
            f"form: {_short(raw)} is not an object {{'form': 'exp2', 'psi': [...]}}"
        )
    form = raw.get("form")
    if form not in SIGNATURE_FORMS:
        raise StationsError(f"form: {form!r} is not one of {', '.join(SIGNATURE_FORMS)}")
    allowed = SIGNATURE_FIELDS[form]
    for key in raw:
        if key not in allowed:
            raise StationsError(f"{field_name(key)}: unknown field (allowed: {', '.join(allowed)})")
    if form == "polynomial":
        terms = raw.get("terms")
        if not isinstance(terms, list):
            raise StationsError(f"terms: {_short(terms)} is not a list of [degree, coefficient]")
        return PolynomialSignature(tuple(terms), raw.get("d_min_s"), raw.get("d_max_s"))
    if form == "piecewise":
        for key in ("durations_s", "energies_j"):
            if not isinstance(raw.get(key), list):
                raise StationsError(f"{key}: {_short(raw.get(key))} is not a list of numbers")
        return PiecewiseSignature(tuple(raw["durations_s"]), tuple(raw["energies_j"]))
    if "psi" not in raw:
        raise StationsError("psi: missing (need [ψ1, ψ2, ψ3, ψ4])")
    psi = raw["psi"]
    if not isinstance(psi, list):
        raise StationsError(f"psi: {_short(psi)} is not a list of 4 numbers")
    d_min, d_max = raw.get("d_min_s"), raw.get("d_max_s")
    return Exp2Signature(tuple(psi), d_min, d_max)  # type: ignore[arg-type]


def station_to_dict(station: Station) -> dict[str, Any]:
    """The JSON object of a station file (inverse of :func:`station_from_dict`)."""
    ops = []
    for op in station.operations:
        d: dict[str, Any] = {"id": op.id, "robot": op.robot, "kind": op.kind, "d_min_s": op.d_min_s}
        if op.d_max_s is not None:
            d["d_max_s"] = op.d_max_s
        if op.signature is not None:
            d["signature"] = op.signature.to_dict()
        d["zones"] = list(op.zones)
        if op.stochastic is not None:
            d["stochastic"] = op.stochastic.to_dict()
        if op.mode_powers_w is not None:
            d["mode_powers_w"] = dict(op.mode_powers_w)
        if op.peak_power is not None:
            d["peak_power"] = op.peak_power.to_dict()
        ops.append(d)
    out: dict[str, Any] = {
        "name": station.name,
        "deadline_s": station.deadline_s,
        "gamma": station.gamma,
        "robots": list(station.robots),
        "zones": list(station.zones),
        "operations": ops,
        "precedences": [list(p) for p in station.precedences],
    }
    if station.is_cyclic:
        out["cycle_time_s"] = station.cycle_time_s
        out["lags"] = [lag.to_dict() for lag in station.lags]
    if station.power_modes:
        out["power_modes"] = {r: [m.to_dict() for m in ms] for r, ms in station.power_modes.items()}
    return out


def save_station(station: Station, path: str | os.PathLike, **provenance_extra: object) -> Path:
    """Write a station file atomically, with a ``provenance`` record."""
    data = station_to_dict(station)
    data["provenance"] = provenance(**provenance_extra)
    path = Path(path)
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return path


def _short(value: Any) -> str:
    text = json.dumps(value) if _jsonable(value) else repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _jsonable(value: Any) -> bool:
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True
