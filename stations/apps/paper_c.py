"""The experiment of thesis §4.3 (Paper C): a ten-station line, Table 4.2 and Fig. 4.8.

For each station model (A: Station A from its RAPID modules and signatures; B: the B-type
station) the ten-station stand-in line of ``assets/lines/`` (``line_a.json``, ``line_b.json``,
made by ``scripts/make_lines.py``) is optimised station by station (§3.4, even γ_z split,
t_d = t^aim) and simulated under policies 0, 1, 2; the default line (no optimisation) runs
under policy 0. The report compares each number with the band of issue 14 around the thesis
(Table 4.2: relative energy 0.757 for A, about 0.78 for B; cycle-time mean +0.6 / −0.2 /
−1.7 % and variance ×1.35 / ×2.27 / ×2.19 for optimised P0 / P1 / P2).

Station A's signature library is not shipped: :func:`station_a_library` builds it in the
output folder as the demo does (the v_tcp and AccSet sweeps of every move, minutes of CPU),
resumable after an interruption (the sweep's journal) and reused by the next run.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from robots.assets import ASSETS_DIR
from sigfit.batch import run_batch
from sigfit.library import SignatureLibrary
from sigfit.pipeline import PipelineEvaluator
from stations.errors import StationsError
from stations.line.line import Line
from stations.line.line_file import load_line
from stations.line.optimize import DEFAULT_METHOD, LineResult, optimise_line
from stations.rapid_io.build import parse_robot_programs
from stations.rapid_io.description import load_station_description

LINES_DIR = ASSETS_DIR / "lines"
STATION_A = ASSETS_DIR / "stations" / "station_a"
LIBRARY_NAME = "station_a_library.h5"
#: The demo's sweep (stations.apps.demo.DemoSettings): the same signatures as ``esig demo``.
SWEEP_PARAMETERS = ("v_tcp", "acc")
SWEEP_POINTS = 6
SWEEP_SPAN = 2.0

#: Table 4.2 (station model A) and §4.3 (model B), thesis L410–L421.
THESIS = {
    "A": {
        "relative_energy": 0.757,
        "mean_s": {
            "default_p0": 97.7,
            "optimised_p0": 98.3,
            "optimised_p1": 97.5,
            "optimised_p2": 96.0,
        },
        "variance_s2": {
            "default_p0": 0.398,
            "optimised_p0": 0.537,
            "optimised_p1": 0.905,
            "optimised_p2": 0.871,
        },
    },
    "B": {"relative_energy": 0.78},
}
#: The bands of issue 14 ("Done when"): relative energy per model, and the change of the
#: cycle-time mean against the default P0 per optimised policy (fractions).
ENERGY_BANDS = {"A": (0.73, 0.79), "B": (0.75, 0.81)}
MEAN_CHANGE_BANDS = {
    "optimised_p0": (0.0, 0.01),
    "optimised_p1": (-0.005, 0.005),
    "optimised_p2": (-0.03, -0.01),
}
#: How cleaning enters each station's chance constraint in the experiment: the thesis's
#: normal approximation of a station's whole stochastic part (L141), the jumps of Fig. 2.2
#: included; the optimised timings are then simulated with the jumps as they are (L404).
CLEANING = "normal"
POLICY_KEYS = ("default_p0", "optimised_p0", "optimised_p1", "optimised_p2")


def station_a_library(
    out_dir: Path, workers: int | None = None, progress: Callable[[str], None] | None = None
) -> Path:
    """Station A's signature library in ``out_dir`` (built there unless already present)."""
    return station_library(STATION_A, Path(out_dir) / LIBRARY_NAME, workers, progress)


def station_library(
    station_dir: Path,
    path: Path,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """The signature library of a RAPID station folder at ``path`` (built unless present).

    The sweep of :mod:`stations.apps.demo` (v_tcp and AccSet, 6 points, span 2, seed 0,
    ``simulated`` data set). An interrupted build resumes from its journal
    (``<library>.partial/``) with the same call.
    """
    path = Path(path)
    if path.is_file():
        SignatureLibrary.load(path)  # a file that does not load is an error, not rebuilt
        return path
    say = progress or (lambda _m: None)
    description = load_station_description(station_dir)
    robots = parse_robot_programs(description)
    by_model: dict[tuple[str, str | None], list] = {}
    for r in robots:
        p = next(q for q in description.robots if q.name == r.robot)
        by_model.setdefault((p.model, p.tool), []).append(r.program)
    if len(by_model) != 1:  # one library file per run_batch call
        raise StationsError(f"{station_dir}: robots of several models; one library holds one")
    (((model, tool), programs),) = by_model.items()
    say(f"{description.name} library: sweeping {len(programs)} robots' moves into {path}")
    run_batch(
        programs,
        PipelineEvaluator(model, tool, datasets=("simulated",)),
        path,
        parameters=SWEEP_PARAMETERS,
        n_points=SWEEP_POINTS,
        span=SWEEP_SPAN,
        seed=0,
        dataset="simulated",
        workers=workers,
        progress=sys.stderr if sys.stderr.isatty() else None,
    )
    return path


def paper_c_lines(library: Path | None, models=("A", "B")) -> dict[str, Line]:
    """The stand-in lines of ``assets/lines/`` per station model."""
    out = {}
    for m in models:
        path = LINES_DIR / f"line_{m.lower()}.json"
        out[m] = load_line(path, library=library if m == "A" else None)
    return out


def model_report(result: LineResult) -> dict[str, Any]:
    """One model's part of ``report.json`` (the layout of issue 14, plus the bands)."""
    aim = result.line.aim_s
    policies = {}
    for key in POLICY_KEYS:
        run = result.runs[key]
        met = float((run.cycle_s <= aim * (1 + 1e-12)).mean())
        policies[key] = {
            "mean_s": run.mean_s,
            "variance_s2": run.variance_s2,
            "p_meet_aim": met,
            "quantiles_s": run.quantiles_s(),
            "throughput_per_h": run.throughput_per_h,
        }
    base = policies["default_p0"]
    bands = {}
    for key, (lo, hi) in MEAN_CHANGE_BANDS.items():
        change = policies[key]["mean_s"] / base["mean_s"] - 1.0
        ratio = (
            policies[key]["variance_s2"] / base["variance_s2"]
            if base["variance_s2"] > 0
            else math.inf
        )
        bands[key] = {
            "mean_change": change,
            "mean_band": [lo, hi],
            "mean_in_band": lo <= change <= hi,
            "variance_ratio": ratio,
            "variance_up": ratio > 1.0,
        }
    return {
        "relative_energy": result.relative_energy,
        "energy_j": result.energy_j,
        "default_energy_j": result.default_energy_j,
        "stations": [
            {
                "name": p.name,
                "relative_energy": p.relative_energy,
                "status": p.status,
                "gamma": p.gamma,
                "energy_j": p.energy_j,
                "default_energy_j": p.default_energy_j,
            }
            for p in result.plans
        ],
        "policies": policies,
        "p_meet_deadline_line": result.aim["optimised"].probability,
        "p_meet_deadline_line_interval": [
            result.aim["optimised"].lower,
            result.aim["optimised"].upper,
        ],
        "bands": bands,
        "line": result.to_json_dict(),
    }


def run_paper_c(
    lines: Mapping[str, Line],
    n_cycles: int = 100_000,
    seed: int = 0,
    split: str = "even",
    method: str = DEFAULT_METHOD,
    progress: Callable[[str], None] | None = None,
    cleaning: str = CLEANING,
) -> tuple[dict[str, Any], dict[str, LineResult]]:
    """Optimise and simulate every model's line; returns (report, results by model)."""
    results = {
        m: optimise_line(
            line, 0, split, method, n_cycles, seed, cleaning=cleaning, progress=progress
        )
        for m, line in lines.items()
    }
    models = {}
    for m, res in results.items():
        rep = model_report(res)
        lo, hi = ENERGY_BANDS.get(m, (math.nan, math.nan))
        rep["relative_energy_band"] = [lo, hi]
        rep["relative_energy_in_band"] = lo <= rep["relative_energy"] <= hi
        rep["thesis"] = THESIS.get(m, {})
        models[m] = rep
    report = {
        "models": models,
        "settings": {
            "n_cycles": n_cycles,
            "seed": seed,
            "split": split,
            "method": method,
            "cleaning": cleaning,
            "policy_of_deadline": 0,
        },
    }
    return report, results


def format_report(report: Mapping[str, Any]) -> str:
    """Table 4.2 per model as text, with the thesis's numbers where it has them."""
    out = []
    for m, rep in report["models"].items():
        th = rep.get("thesis", {})
        out.append(
            f"station model {m}: relative energy {rep['relative_energy']:.3f} "
            f"(thesis {th.get('relative_energy', '—')}, band {rep['relative_energy_band']})"
        )
        out.append(
            f"  {'':14} {'mean [s]':>9} {'thesis':>7} {'var [s2]':>9} {'thesis':>7} "
            f"{'P(<= t_aim)':>11}"
        )
        for key in POLICY_KEYS:
            p = rep["policies"][key]
            tm = th.get("mean_s", {}).get(key)
            tv = th.get("variance_s2", {}).get(key)
            out.append(
                f"  {key:14} {p['mean_s']:9.3f} {'—' if tm is None else f'{tm:.1f}':>7} "
                f"{p['variance_s2']:9.4f} {'—' if tv is None else f'{tv:.3f}':>7} "
                f"{p['p_meet_aim']:11.4f}"
            )
        for key, b in rep["bands"].items():
            out.append(
                f"  {key}: mean {100 * b['mean_change']:+.2f} % (band "
                f"{100 * b['mean_band'][0]:+.1f}…{100 * b['mean_band'][1]:+.1f} %: "
                f"{'in' if b['mean_in_band'] else 'OUT'}), variance ×{b['variance_ratio']:.2f}"
            )
        out.append(
            "  per station: "
            + ", ".join(
                f"{s['name']} {s['relative_energy']:.3f}"
                + ("" if s["status"] == "optimal" else f" ({s['status']})")
                for s in rep["stations"]
            )
        )
    return "\n".join(out)
