"""A signature library: many signatures in one HDF5 file, with a JSON export for other tools.

The file layout is documented in ``sigfit/LIBRARY_FORMAT.md`` (schema version
:data:`SCHEMA_VERSION`); :meth:`SignatureLibrary.load` refuses other formats and versions.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robots.provenance import atomic_output
from sigfit.envelope import ENVELOPE, Envelope, sweep_from_dict
from sigfit.errors import LibraryError, SigfitError
from sigfit.signature import Signature
from sigfit.sweep import Sweep

FORMAT_NAME = "esig-signature-library"
JSON_FORMAT_NAME = "esig-signature-table"
SCHEMA_VERSION = 3
#: Versions :meth:`SignatureLibrary.load` reads. Versions 1 and 2 are refused: their v_tcp and
#: v_ori values scaled every move of an operation by one factor, where version 3's cap every
#: move at the value (``sigfit.operation.Operation.with_parameter``); read as version 3, the
#: writer would emit other speeds than the sweep ran (``stations.rapid_io.retime``).
READABLE_VERSIONS = (3,)
EQUATION = (
    "g(d) = psi1*exp(psi2*d) + psi3*exp(psi4*d); d [s], g [J], psi1, psi3 [J], psi2, psi4 [1/s]"
)


@dataclass(frozen=True)
class SweepNote:
    """A sweep without a signature: ``"insensitive"`` (the parameter hardly changes the
    duration) or ``"failed"`` (the planner or energy chain rejected a setting)."""

    robot: str
    operation_id: str
    parameter: str
    status: str
    message: str
    operation: dict = field(default_factory=dict)
    sweep: Sweep | None = None

    def __post_init__(self) -> None:
        if self.status not in ("insensitive", "failed"):
            raise LibraryError(f"SweepNote.status {self.status!r}; allowed insensitive, failed")

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.robot, self.operation_id, self.parameter)


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _float_or_nan(x) -> float:
    return float("nan") if x is None else float(x)


class SignatureLibrary:
    """Signatures keyed by (robot, operation id, parameter), plus notes on unfitted sweeps.

    Args:
        signatures: the signatures (keys must be unique).
        notes: sweeps without a signature.
        provenance: how the library was made (``robots.provenance.provenance()``).
    """

    def __init__(
        self,
        signatures: Iterable[Signature] = (),
        notes: Iterable[SweepNote] = (),
        provenance: dict | None = None,
    ) -> None:
        self._signatures: dict[tuple[str, str, str], Signature] = {}
        for s in signatures:
            key = (s.robot, s.operation_id, s.parameter)
            if key in self._signatures:
                raise LibraryError(f"two signatures for {'/'.join(key)}")
            self._signatures[key] = s
        self.notes: tuple[SweepNote, ...] = tuple(sorted(notes, key=lambda n: n.key))
        self.provenance: dict = dict(provenance or {})

    def __len__(self) -> int:
        return len(self._signatures)

    def __iter__(self) -> Iterator[Signature]:
        return iter(self._signatures[k] for k in sorted(self._signatures))

    def __eq__(self, other: object) -> bool:
        """Same signatures (every number) and notes; provenance (creation time) is ignored."""
        if not isinstance(other, SignatureLibrary):
            return NotImplemented
        return self.to_json(include_provenance=False) == other.to_json(include_provenance=False)

    def robots(self) -> tuple[str, ...]:
        return tuple(sorted({k[0] for k in self._signatures}))

    def operations(self, robot: str) -> tuple[str, ...]:
        return tuple(sorted({k[1] for k in self._signatures if k[0] == robot}))

    def parameters(self, robot: str, operation_id: str) -> tuple[str, ...]:
        return tuple(sorted(k[2] for k in self._signatures if k[:2] == (robot, operation_id)))

    def get(self, robot: str, operation_id: str, parameter: str | None = None) -> Signature:
        """The signature of ``operation_id`` on ``robot``.

        ``parameter`` None picks the envelope signature when there is one (several
        parameters swept: the cheapest per duration, thesis L225), else the only one, else
        ``v_tcp`` (the thesis finds linear velocity the most effective overall).

        Raises:
            LibraryError: no such signature; the message lists what there is.
        """
        params = self.parameters(robot, operation_id)
        if parameter is None and params:
            parameter = (
                ENVELOPE
                if ENVELOPE in params
                else params[0]
                if len(params) == 1
                else ("v_tcp" if "v_tcp" in params else None)
            )
            if parameter is None:
                raise LibraryError(
                    f"{robot}/{operation_id} has signatures for "
                    f"{', '.join(params)}; "
                    "name the parameter"
                )
        try:
            return self._signatures[(robot, operation_id, parameter)]
        except KeyError:
            if not params:
                ops = self.operations(robot)
                have = (
                    f"its operations: {', '.join(ops)}"
                    if ops
                    else f"robots: {', '.join(self.robots()) or 'none'}"
                )
                raise LibraryError(f"no signature for {robot}/{operation_id}; {have}") from None
            raise LibraryError(
                f"no {parameter!r} signature for {robot}/{operation_id}; it has {', '.join(params)}"
            ) from None

    # -- JSON ---------------------------------------------------------------------------

    @staticmethod
    def _signature_record(s: Signature, include_provenance: bool) -> dict:
        record = {
            "robot": s.robot,
            "operation_id": s.operation_id,
            "parameter": s.parameter,
            "parameter_unit": s.parameter_unit,
            "dataset": s.dataset,
            "psi": list(s.psi),
            "d_min_s": s.d_min_s,
            "d_max_s": s.d_max_s,
            "rmse_j": s.rmse_j,
            "r2": _finite_or_none(s.r2),
            "max_rel_error": s.max_rel_error,
            "quality": s.quality,
            "message": s.message,
            "operation": s.operation,
            "inverse": {
                "planned_duration_s": [float(v) for v in s.sweep.planned_durations_s],
                "parameter_value": [float(v) for v in s.sweep.parameter_values],
                "parameter": (
                    list(s.sweep.parameters)
                    if s.parameter == ENVELOPE
                    else [s.parameter] * s.sweep.n_points
                ),
            },
            "sweep": s.sweep.to_dict(),
        }
        peak = s.peak_power
        if peak is not None:  # for other tools; from_json refits it from the sweep
            record["peak_power"] = peak.to_dict()
        if include_provenance:
            record["provenance"] = s.provenance
        return record

    def to_json(self, include_provenance: bool = True) -> dict:
        """The ψ table for other tools (format ``esig-signature-table``; LIBRARY_FORMAT.md).

        Holds everything :meth:`from_json` needs, so the table round-trips.
        """
        out = {
            "format": JSON_FORMAT_NAME,
            "schema_version": SCHEMA_VERSION,
            "equation": EQUATION,
            "signatures": [self._signature_record(s, include_provenance) for s in self],
            "notes": [
                {
                    "robot": n.robot,
                    "operation_id": n.operation_id,
                    "parameter": n.parameter,
                    "status": n.status,
                    "message": n.message,
                    "operation": n.operation,
                    "sweep": None if n.sweep is None else n.sweep.to_dict(),
                }
                for n in self.notes
            ],
        }
        if include_provenance:
            out["provenance"] = self.provenance
        return out

    @classmethod
    def from_json(cls, data: dict) -> SignatureLibrary:
        """Rebuild a library from :meth:`to_json` output.

        Raises:
            LibraryError: another format or schema version, or a missing field.
        """
        version = data.get("schema_version")
        if data.get("format") != JSON_FORMAT_NAME or version not in READABLE_VERSIONS:
            raise LibraryError(
                f"JSON format {data.get('format')!r} version {version!r}; expected "
                f"{JSON_FORMAT_NAME!r} version {' or '.join(map(str, READABLE_VERSIONS))}"
            )
        try:
            sigs = [
                Signature(
                    robot=r["robot"],
                    operation_id=r["operation_id"],
                    parameter=r["parameter"],
                    dataset=r["dataset"],
                    psi=tuple(r["psi"]),
                    d_min_s=r["d_min_s"],
                    d_max_s=r["d_max_s"],
                    sweep=sweep_from_dict(r["sweep"]),
                    rmse_j=r["rmse_j"],
                    r2=_float_or_nan(r["r2"]),
                    max_rel_error=r["max_rel_error"],
                    quality=r["quality"],
                    message=r["message"],
                    operation=r["operation"],
                    provenance=r.get("provenance", {}),
                )
                for r in data["signatures"]
            ]
            notes = [
                SweepNote(
                    n["robot"],
                    n["operation_id"],
                    n["parameter"],
                    n["status"],
                    n["message"],
                    n["operation"],
                    None if n["sweep"] is None else Sweep.from_dict(n["sweep"]),
                )
                for n in data["notes"]
            ]
        except KeyError as e:
            raise LibraryError(f"JSON signature table: missing field {e}") from e
        return cls(sigs, notes, data.get("provenance", {}))

    def save_json(self, path: str | os.PathLike) -> None:
        with atomic_output(path) as tmp:
            Path(tmp).write_text(json.dumps(self.to_json(), indent=1, allow_nan=False) + "\n")

    @classmethod
    def load_json(cls, path: str | os.PathLike) -> SignatureLibrary:
        try:
            return cls.from_json(json.loads(Path(path).read_text()))
        except (OSError, json.JSONDecodeError) as e:
            raise LibraryError(f"{path}: cannot read JSON signature table: {e}") from e

    # -- HDF5 ---------------------------------------------------------------------------

    def save(self, path: str | os.PathLike) -> None:
        """Write the library as HDF5 (LIBRARY_FORMAT.md), atomically."""
        import h5py

        with atomic_output(path) as tmp, h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT_NAME
            f.attrs["schema_version"] = SCHEMA_VERSION
            f.attrs["equation"] = EQUATION
            f.attrs["provenance"] = json.dumps(self.provenance, sort_keys=True)
            sig_root = f.create_group("signatures")
            for s in self:
                g = (
                    sig_root.require_group(s.robot)
                    .require_group(s.operation_id)
                    .create_group(s.parameter)
                )
                g.attrs["parameter_unit"] = s.parameter_unit
                g.attrs["dataset"] = s.dataset
                g.attrs["psi"] = np.array(s.psi, dtype=float)
                for name in ("d_min_s", "d_max_s", "rmse_j", "r2", "max_rel_error"):
                    g.attrs[name] = float(getattr(s, name))
                g.attrs["quality"] = s.quality
                g.attrs["message"] = s.message
                g.attrs["operation"] = json.dumps(s.operation, sort_keys=True)
                g.attrs["provenance"] = json.dumps(s.provenance, sort_keys=True)
                if s.parameter == ENVELOPE:
                    _write_envelope(g.create_group("envelope"), s.sweep)
                else:
                    _write_sweep(g.create_group("sweep"), s.sweep)
            note_root = f.create_group("notes")
            for n in self.notes:
                g = (
                    note_root.require_group(n.robot)
                    .require_group(n.operation_id)
                    .create_group(n.parameter)
                )
                g.attrs["status"] = n.status
                g.attrs["message"] = n.message
                g.attrs["operation"] = json.dumps(n.operation, sort_keys=True)
                if n.sweep is not None:
                    _write_sweep(g.create_group("sweep"), n.sweep)

    @classmethod
    def load(cls, path: str | os.PathLike) -> SignatureLibrary:
        """Read a library written by :meth:`save`.

        Raises:
            LibraryError: missing or unreadable file, another format or schema version.
        """
        import h5py

        try:
            f = h5py.File(path, "r")
        except OSError as e:
            raise LibraryError(f"{path}: cannot open signature library: {e}") from e
        where = ["/"]  # the HDF5 path being read, for the message of anything malformed
        try:
            with f:
                fmt, version = f.attrs.get("format"), f.attrs.get("schema_version")
                fmt = None if fmt is None else str(fmt)
                if not (version is None or _is_integer(version)):
                    shown = version.item() if isinstance(version, np.generic) else version
                    raise LibraryError(
                        f"{path}: /.schema_version = {shown!r} is not an integer version"
                    )
                version = None if version is None else int(version)
                if fmt != FORMAT_NAME or version not in READABLE_VERSIONS:
                    raise LibraryError(
                        f"{path}: format {fmt!r} version {version!r}; expected "
                        f"{FORMAT_NAME!r} version {' or '.join(map(str, READABLE_VERSIONS))}"
                    )
                sigs, notes = [], []
                for robot, op_id, parameter, g in _leaves(f, "signatures", where):
                    a = g.attrs
                    fields = dict(
                        robot=robot,
                        operation_id=op_id,
                        parameter=parameter,
                        dataset=str(a["dataset"]),
                        psi=tuple(float(v) for v in a["psi"]),
                        d_min_s=float(a["d_min_s"]),
                        d_max_s=float(a["d_max_s"]),
                        rmse_j=float(a["rmse_j"]),
                        r2=float(a["r2"]),
                        max_rel_error=float(a["max_rel_error"]),
                        quality=str(a["quality"]),
                        message=str(a["message"]),
                        operation=_json_attr(a, "operation"),
                        provenance=_json_attr(a, "provenance"),
                    )
                    sweep = (  # last: ``where`` then names the sweep's group
                        _read_envelope(_child_group(g, "envelope", where))
                        if parameter == ENVELOPE
                        else _read_sweep(_child_group(g, "sweep", where))
                    )
                    where[0] = g.name
                    sigs.append(Signature(sweep=sweep, **fields))
                for robot, op_id, parameter, g in _leaves(f, "notes", where):
                    a = g.attrs
                    notes.append(
                        SweepNote(
                            robot,
                            op_id,
                            parameter,
                            str(a["status"]),
                            str(a["message"]),
                            _json_attr(a, "operation"),
                            _read_sweep(_child_group(g, "sweep", where)) if "sweep" in g else None,
                        )
                    )
                where[0] = "/"
                provenance = _json_attr(f.attrs, "provenance")
        except LibraryError:
            raise
        except KeyError as e:  # h5py: a missing attribute, group or data set
            raise LibraryError(f"{path}: {where[0]}: missing {_key(e)}") from None
        except (ValueError, TypeError, AttributeError, OSError, SigfitError) as e:
            raise LibraryError(f"{path}: {where[0]}: malformed: {e}") from None
        return cls(sigs, notes, provenance)


def _is_integer(value) -> bool:
    """An HDF5 attribute that is an integer (numpy or Python), not a float or a string."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _key(error: KeyError) -> str:
    """The name a KeyError was about, without h5py's wording around it."""
    text = str(error.args[0]) if error.args else str(error)
    match = re.search(r"'([^'\s]+)'", text)
    return repr(match[1]) if match else text


def _json_attr(attrs, name: str):
    """A JSON attribute, decoded; non-JSON text is a ValueError naming the attribute."""
    try:
        return json.loads(attrs[name])
    except json.JSONDecodeError as e:
        raise ValueError(f"attribute {name!r} is not JSON ({e.msg})") from None


def _child_group(parent, name: str, where: list[str]):
    """``parent[name]``, which must be a group; ``where[0]`` becomes its HDF5 path."""
    import h5py

    where[0] = parent.name  # a missing child is reported at its parent
    child = parent[name]
    where[0] = child.name
    if not isinstance(child, h5py.Group):
        raise ValueError(f"{child.name} is a {type(child).__name__}, expected a group")
    return child


def _leaves(f, root: str, where: list[str]):
    """(robot, operation id, parameter, group) of every ``/<root>/<robot>/<op>/<param>``."""
    for robot in _child_group(f, root, where):
        rg = _child_group(f[root], robot, where)
        for op_id in rg:
            og = _child_group(rg, op_id, where)
            for parameter in og:
                yield robot, op_id, parameter, _child_group(og, parameter, where)


def _write_sweep(g, sweep: Sweep) -> None:
    g.attrs["operation_id"] = sweep.operation_id
    g.attrs["parameter"] = sweep.parameter
    g.attrs["status"] = sweep.status
    g.attrs["message"] = sweep.message
    g.attrs["seed"] = int(sweep.seed)
    g.create_dataset("parameter_values", data=np.asarray(sweep.parameter_values, dtype=float))
    g["parameter_values"].attrs["unit"] = sweep.parameter_unit
    g.create_dataset("planned_duration_s", data=np.asarray(sweep.planned_durations_s, dtype=float))
    g["planned_duration_s"].attrs["unit"] = "s"
    for name in sweep.datasets:
        dg = g.create_group(name)
        dg.create_dataset("duration_s", data=np.asarray(sweep.durations_s[name], dtype=float))
        dg.create_dataset("energy_j", data=np.asarray(sweep.energies_j[name], dtype=float))
        dg["duration_s"].attrs["unit"] = "s"
        dg["energy_j"].attrs["unit"] = "J"
        _write_peaks(dg, sweep, name)


def _write_peaks(dg, points, name: str) -> None:
    """The optional peak and standstill powers of one data set (LIBRARY_FORMAT.md)."""
    for key, values in (
        ("peak_power_w", points.peak_powers_w),
        ("standstill_power_w", points.standstill_powers_w),
    ):
        if name in values:
            dg.create_dataset(key, data=np.asarray(values[name], dtype=float))
            dg[key].attrs["unit"] = "W"


def _read_optional(g, names: list[str], key: str) -> dict[str, np.ndarray]:
    # absent in libraries written before peaks were recorded: the sweep then has none
    return {n: np.asarray(g[n][key][()], dtype=float) for n in names if key in g[n]}


def _read_sweep(g) -> Sweep:
    names = [k for k in g if isinstance(g[k], type(g))]
    return Sweep(
        operation_id=str(g.attrs["operation_id"]),
        parameter=str(g.attrs["parameter"]),
        parameter_values=np.asarray(g["parameter_values"][()], dtype=float),
        planned_durations_s=np.asarray(g["planned_duration_s"][()], dtype=float),
        durations_s={n: np.asarray(g[n]["duration_s"][()], dtype=float) for n in names},
        energies_j={n: np.asarray(g[n]["energy_j"][()], dtype=float) for n in names},
        status=str(g.attrs["status"]),
        message=str(g.attrs["message"]),
        seed=int(g.attrs["seed"]),
        peak_powers_w=_read_optional(g, names, "peak_power_w"),
        standstill_powers_w=_read_optional(g, names, "standstill_power_w"),
    )


def _write_envelope(g, envelope: Envelope) -> None:
    """The envelope's sweeps (``sweeps/<parameter>/``, as a signature's ``sweep/``) and its
    point table, for other tools (a reader rebuilds the envelope from the sweeps)."""
    g.attrs["operation_id"] = envelope.operation_id
    g.attrs["dataset"] = envelope.dataset
    sweeps = g.create_group("sweeps")
    for sweep in envelope.sweeps:
        _write_sweep(sweeps.create_group(sweep.parameter), sweep)
    g.create_dataset("parameter", data=np.array(envelope.parameters, dtype="S8"))
    g.create_dataset("parameter_value", data=envelope.parameter_values)
    g.create_dataset("planned_duration_s", data=envelope.planned_durations_s)
    g["planned_duration_s"].attrs["unit"] = "s"
    for name in envelope.datasets:
        dg = g.create_group(name)
        dg.create_dataset("duration_s", data=envelope.durations_s[name])
        dg.create_dataset("energy_j", data=envelope.energies_j[name])
        dg["duration_s"].attrs["unit"] = "s"
        dg["energy_j"].attrs["unit"] = "J"
        _write_peaks(dg, envelope, name)


def _read_envelope(g) -> Envelope:
    sweeps = g["sweeps"]
    return Envelope(
        str(g.attrs["operation_id"]),
        str(g.attrs["dataset"]),
        tuple(_read_sweep(sweeps[p]) for p in sweeps),
    )
