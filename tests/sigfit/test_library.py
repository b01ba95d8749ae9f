"""Signature libraries: HDF5 and JSON round trips, schema checks, look-up."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from sigfit import LibraryError, SignatureLibrary, SweepNote
from sigfit.library import SCHEMA_VERSION


@pytest.fixture
def library(synthetic_signatures) -> SignatureLibrary:
    sigs = list(synthetic_signatures.values())
    note = SweepNote("synthetic", "Tspot.op09", "v_ori", "insensitive", "no change", {})
    return SignatureLibrary(sigs, [note], {"esig_version": "test", "seed": 7})


def _same_numbers(a, b) -> None:
    assert len(a) == len(b)
    for sa, sb in zip(a, b, strict=True):
        assert (sa.robot, sa.operation_id, sa.parameter, sa.dataset) == (
            sb.robot,
            sb.operation_id,
            sb.parameter,
            sb.dataset,
        )
        # Bit-exact: HDF5 stores float64, JSON writes repr(float), both round-trip doubles.
        assert sa.psi == sb.psi
        assert (sa.d_min_s, sa.d_max_s, sa.rmse_j, sa.max_rel_error) == (
            sb.d_min_s,
            sb.d_max_s,
            sb.rmse_j,
            sb.max_rel_error,
        )
        for name in sa.sweep.datasets:
            assert np.array_equal(sa.sweep.energies_j[name], sb.sweep.energies_j[name])
            assert np.array_equal(sa.sweep.durations_s[name], sb.sweep.durations_s[name])
            assert np.array_equal(sa.sweep.peak_powers_w[name], sb.sweep.peak_powers_w[name])
            assert np.array_equal(
                sa.sweep.standstill_powers_w[name], sb.sweep.standstill_powers_w[name]
            )
        # p̂ is refitted on reading from the same points: the same coefficients, bit for bit
        assert sa.peak_power is not None and sa.peak_power == sb.peak_power
        assert np.array_equal(sa.sweep.parameter_values, sb.sweep.parameter_values)
        d = np.linspace(sa.d_min_s, sa.d_max_s, 7)
        assert np.array_equal(sa.energy_j(d), sb.energy_j(d))
        assert sa.parameter_for_duration(d[3]) == sb.parameter_for_duration(d[3])


def test_hdf5_round_trip(library, tmp_path):
    path = tmp_path / "lib.h5"
    library.save(path)
    back = SignatureLibrary.load(path)
    _same_numbers(library, back)
    assert back == library and back.notes == library.notes
    assert back.provenance == library.provenance
    with h5py.File(path) as f:  # the documented layout (LIBRARY_FORMAT.md)
        g = f["signatures/synthetic/Tspot.op00/v_tcp"]
        assert f.attrs["schema_version"] == SCHEMA_VERSION
        assert g["sweep/simulated/energy_j"].attrs["unit"] == "J"
        assert tuple(g.attrs["psi"]) == library.get("synthetic", "Tspot.op00", "v_tcp").psi


def test_json_round_trip(library, tmp_path):
    path = tmp_path / "lib.json"
    library.save_json(path)
    data = json.loads(path.read_text())
    assert data["format"] == "esig-signature-table" and data["schema_version"] == SCHEMA_VERSION
    row = data["signatures"][0]
    assert set(row) >= {
        "robot",
        "operation_id",
        "parameter",
        "psi",
        "d_min_s",
        "d_max_s",
        "r2",
        "inverse",
    }
    back = SignatureLibrary.load_json(path)
    _same_numbers(library, back)
    assert back == library


def test_wrong_schema_is_refused(library, tmp_path):
    path = tmp_path / "lib.h5"
    library.save(path)
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = SCHEMA_VERSION + 1
    with pytest.raises(LibraryError, match=f"version {SCHEMA_VERSION + 1}"):
        SignatureLibrary.load(path)
    with pytest.raises(LibraryError, match="cannot open"):
        SignatureLibrary.load(tmp_path / "missing.h5")
    with pytest.raises(LibraryError, match="expected 'esig-signature-table'"):
        SignatureLibrary.from_json({"format": "other"})


def test_get(library):
    assert library.get("synthetic", "Tspot.op01").parameter == "v_tcp"  # several: v_tcp
    assert library.get("synthetic", "Tspot.op01", "acc").parameter == "acc"
    with pytest.raises(LibraryError, match="its operations: Tspot.op00"):
        library.get("synthetic", "Tspot.op77")
    with pytest.raises(LibraryError, match="robots: synthetic"):
        library.get("ur5", "Tspot.op00")
    with pytest.raises(LibraryError, match="it has acc, ramp, v_ori, v_tcp"):
        library.get("synthetic", "Tspot.op00", "jerk")


def _corrupt(path, how: str) -> str:
    """Damage a saved library in one way; return the HDF5 path (or text) the error must name."""
    if how == "garbage":
        path.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 64)
        return "cannot open signature library"
    if how == "truncated":
        path.write_bytes(path.read_bytes()[:4096])
        return "cannot open signature library"
    with h5py.File(path, "r+") as f:
        if how == "float_version":
            f.attrs["schema_version"] = 1.5
            return "/.schema_version = 1.5 is not an integer version"
        if how == "text_version":
            f.attrs["schema_version"] = "one"
            return "/.schema_version = 'one' is not an integer version"
        if how == "provenance":
            f.attrs["provenance"] = "{not json"
            return ": /: malformed: attribute 'provenance' is not JSON"
        if how == "signatures_dataset":
            del f["signatures"]
            f["signatures"] = np.zeros(3)
            return "/signatures is a Dataset, expected a group"
        robot = next(iter(f["signatures"]))
        op = next(iter(f[f"signatures/{robot}"]))
        param = next(iter(f[f"signatures/{robot}/{op}"]))
        g = f[f"signatures/{robot}/{op}/{param}"]
        if how == "missing_psi":
            del g.attrs["psi"]
            return f"/signatures/{robot}/{op}/{param}: missing 'psi'"
        if how == "operation_json":
            g.attrs["operation"] = "[1, 2"
            return f"/signatures/{robot}/{op}/{param}: malformed: attribute 'operation'"
        if how == "sweep_group_missing":
            del g["sweep"]
            return f"/signatures/{robot}/{op}/{param}: missing 'sweep'"
    raise AssertionError(how)


@pytest.mark.parametrize(
    "how",
    [
        "garbage",
        "truncated",
        "float_version",
        "text_version",
        "provenance",
        "signatures_dataset",
        "missing_psi",
        "operation_json",
        "sweep_group_missing",
    ],
)
def test_a_damaged_library_is_one_error_naming_file_and_inner_path(library, tmp_path, how):
    path = tmp_path / "lib.h5"
    library.save(path)
    fragment = _corrupt(path, how)
    with pytest.raises(LibraryError) as info:
        SignatureLibrary.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and fragment in message, message
    assert "\n" not in message
