"""The run file: a :class:`robots.energy.record.RunRecord` in HDF5 (robots/energy/RUN_FILE.md)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import h5py
import numpy as np

from robots.energy.record import RunRecord
from robots.provenance import atomic_output, provenance

#: schema of the run file (robots/energy/RUN_FILE.md)
RUN_FILE_SCHEMA = "esig.run/1"


def write_run_file(record: RunRecord, path: str | Path, **provenance_extra: object) -> None:
    """Write the run file (layout in robots/energy/RUN_FILE.md), atomically, with provenance.

    Args:
        record: the run.
        path: the ``.h5`` file; replaced only once it is complete.
        **provenance_extra: further root attributes (``command``, ``program``, ``tool``).
    """
    prov = provenance(
        model_hash=record.model_hash, seed=record.seed, robot=record.robot_name, **provenance_extra
    )
    with atomic_output(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["schema"] = RUN_FILE_SCHEMA
        for k, v in prov.items():
            f.attrs[k] = v if isinstance(v, int | float | str) else json.dumps(v)
        f.attrs["results_json"] = json.dumps(record.to_json())
        record.trajectory.to_hdf5(f.create_group("trajectory"))
        f.attrs["idle_power_w"] = record.idle_power_w
        f.attrs["dataset_rules_json"] = json.dumps(record.rules.to_json())
        for name, chain in record.chains.items():
            g = f.create_group(f"datasets/{name}")
            if name in record.datasets:
                _write_number_attrs(g, record.datasets[name].to_json())
            _write(g, "t", chain.t_s, "s")
            _write(g, "axis_power_w", chain.drive.dc_power_w, "W")
            _write(g, "motor_torque_nm", chain.drive.motor_torque_nm, "N*m")
            _write(g, "motor_current_a", chain.drive.current_a, "A")
            _write(g, "energised", chain.energised.astype(np.int8), "1")
            s = g.create_group("dc_link")
            s.attrs["step_s"] = chain.supply.step_s
            s.attrs["t0_s"] = float(chain.supply.t_s[0])
            _write(s, "voltage_v", chain.supply.voltage_v[:-1], "V", np.float32)
            s.attrs["final_voltage_v"] = float(chain.supply.voltage_v[-1])
            _write(s, "rectifier_power_w", chain.supply.rectifier_power_w, "W", np.float32)
            _write(s, "ac_power_w", chain.supply.ac_power_w, "W", np.float32)
            _write(s, "bleeder_power_w", chain.supply.bleeder_power_w, "W", np.float32)
            _write(s, "bleeder_on", chain.supply.bleeder_on.astype(np.int8), "1")
            _write(
                s,
                "auxiliary_power_w",
                chain.supply.cabinet_power_w + chain.supply.brake_power_w,
                "W",
                np.float32,
            )
            _write(
                s,
                "load_power_w",
                chain.supply.axis_power_w
                + chain.supply.cabinet_power_w
                + chain.supply.brake_power_w,
                "W",
                np.float32,
            )
        if record.analyser is not None:
            g = f.require_group("datasets/measured")
            if "measured" in record.datasets:
                _write_number_attrs(g, record.datasets["measured"].to_json())
            g.attrs["gain"] = record.analyser.calibration.gain
            g.attrs["offset_w"] = record.analyser.calibration.offset_w
            g.attrs["sample_s"] = record.analyser.sample_s
            g.attrs["t0_s"] = float(record.analyser.t_s[0])
            _write(g, "ac_power_w", record.analyser.power_w, "W", np.float32)
        if record.plant is not None:
            g = f.create_group("plant")
            _write(g, "t", record.plant.t_s, "s")
            _write(g, "q", record.plant.q_rad, "rad")
            _write(g, "qd", record.plant.qd_rad_s, "rad/s")
            _write(g, "actuator_torque_nm", record.plant.actuator_torque_nm, "N*m")
            g.attrs["deviations_json"] = json.dumps(record.plant.deviations.as_dict())
            g.attrs["tracking_error_max_rad"] = record.plant.tracking_error_max_rad
            g.attrs["tracking_error_rms_rad"] = record.plant.tracking_error_rms_rad


def _write_number_attrs(group: h5py.Group, values: Mapping[str, object]) -> None:
    """The numbers of a data set's JSON object as attributes (lists and text stay in JSON)."""
    for k, v in values.items():
        if isinstance(v, int | float):
            group.attrs[k] = v


def _write(group, name: str, data: np.ndarray, unit: str, dtype=None) -> None:
    ds = group.create_dataset(
        name,
        data=data if dtype is None else np.asarray(data, dtype=dtype),
        compression="gzip",
        compression_opts=4,
        shuffle=True,
    )
    ds.attrs["unit"] = unit


#: What :func:`read_run_file` checks in every ``/datasets/<name>`` group: numbers [SI].
_DATASET_NUMBERS = ("energy_j", "peak_power_w", "duration_s")


def read_run_file(path: str | Path) -> dict:
    """The summary of a run file, validated against robots/energy/RUN_FILE.md.

    Returns:
        ``{"schema", "provenance": root attributes, "results": the esig run --json object,
        "rules": the DatasetRules JSON, "datasets": {name: {attribute: value}}}``; the traces
        stay in the file (open it with h5py to plot them).

    Raises:
        RunError: the file cannot be opened as HDF5, has another schema or major version, or
            a required group, attribute or data set is missing or malformed; the message names
            the file and the HDF5 path inside it.
    """
    from robots.errors import RunError

    def fail(where: str, what: str) -> RunError:
        return RunError(f"{path}: {where}: {what}")

    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise RunError(f"{path}: cannot open run file: {e}") from None
    with f:
        try:
            schema = f.attrs.get("schema")
            if not isinstance(schema, str) or schema.split("/")[0] != RUN_FILE_SCHEMA.split("/")[0]:
                raise fail("/.schema", f"{schema!r}; expected {RUN_FILE_SCHEMA!r}")
            if schema != RUN_FILE_SCHEMA:
                raise fail("/.schema", f"{schema!r}: this esig reads {RUN_FILE_SCHEMA!r} only")
            parsed = {}
            for name in ("results_json", "dataset_rules_json"):
                text = f.attrs.get(name)
                if not isinstance(text, str):
                    raise fail(f"/.{name}", "missing or not text")
                try:
                    parsed[name] = json.loads(text)
                except json.JSONDecodeError as e:
                    raise fail(f"/.{name}", f"not JSON ({e.msg})") from None
            datasets_group = f.get("datasets")
            if not isinstance(datasets_group, h5py.Group):
                raise fail("/datasets", "missing, or not a group")
            datasets: dict[str, dict] = {}
            for name, g in datasets_group.items():
                if not isinstance(g, h5py.Group):
                    raise fail(g.name, f"a {type(g).__name__}, expected a group")
                attrs = {
                    k: v.item() if isinstance(v, np.generic) else v for k, v in g.attrs.items()
                }
                for key in _DATASET_NUMBERS:
                    value = attrs.get(key)
                    if not isinstance(value, int | float | np.number) or not np.isfinite(value):
                        raise fail(f"{g.name}.{key}", f"{value!r} is not a finite number")
                datasets[name] = attrs
            provenance_attrs = {
                k: v.item() if isinstance(v, np.generic) else v
                for k, v in f.attrs.items()
                if k not in ("results_json", "dataset_rules_json")
            }
        except (KeyError, ValueError, TypeError, OSError) as e:
            raise RunError(f"{path}: malformed run file: {e}") from None
    return {
        "schema": schema,
        "provenance": provenance_attrs,
        "results": parsed["results_json"],
        "rules": parsed["dataset_rules_json"],
        "datasets": datasets,
    }
