"""Plots of the online experiment (thesis Fig. 5.2 and Paper D's extra plots).

``plot_energy_probability``: relative energy against the simulated P(T ≤ t_d), one curve
per n_opt through the γ values (Fig. 5.2), Wilson intervals as horizontal bars;
``plot_variance_gain``: the online gain against the scale on Var[E_i];
``plot_makespan_variance``: Var[T] against n_opt.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from robots.provenance import atomic_output, provenance


def _label(n_opt: int | None) -> str:
    return "every completion" if n_opt is None else f"$n_{{opt}}$ = {n_opt}"


def _save(fig: Any, path: str | os.PathLike, seed: int, what: str) -> Path:
    path = Path(path)
    meta = {"Software": "esig", "Description": json.dumps(provenance(seed=seed, plot=what))}
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", metadata=meta, dpi=120)
    plt.close(fig)
    return path


def plot_energy_probability(report: dict[str, Any], path: str | os.PathLike) -> Path:
    """Fig. 5.2: relative energy against simulated P(T ≤ t_d), one curve per n_opt."""
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    keys = list(dict.fromkeys(r["n_opt"] for r in report["runs"]))
    for key in keys:
        rows = sorted((r for r in report["runs"] if r["n_opt"] == key), key=lambda r: r["p_meet"])
        p = [r["p_meet"] for r in rows]
        err = [
            [r["p_meet"] - r["p_meet_lower"] for r in rows],
            [r["p_meet_upper"] - r["p_meet"] for r in rows],
        ]
        ax.errorbar(
            p,
            [r["relative_energy"] for r in rows],
            xerr=err,
            marker="o",
            capsize=2,
            label=_label(key),
        )
    ax.set_xlabel("simulated $P(T \\leq t_d)$")
    ax.set_ylabel("energy / energy at $d = \\underline{d}$")
    ax.set_title(
        f"{report['station']}: online re-optimisation ({report['runs'][0]['cycles']} cycles)"
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, report["seed"], "energy against probability (Fig. 5.2)")


def plot_variance_gain(report: dict[str, Any], path: str | os.PathLike) -> Path:
    """The online gain 1 − E_online/E_offline against the scale on Var[E_i]."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    scan = report["variance_scan"]
    ax.plot([s["variance_scale"] for s in scan], [100 * s["online_gain"] for s in scan], marker="o")
    ax.set_xlabel("scale on Var[$E_i$]")
    ax.set_ylabel(f"online gain, $n_{{opt}}$ = {report['scan_n_opt']} vs 1 [%]")
    ax.set_title(f"γ = {report['scan_gamma']}")
    ax.grid(alpha=0.3)
    return _save(fig, path, report["seed"], "online gain against variance")


def plot_makespan_variance(report: dict[str, Any], path: str | os.PathLike) -> Path:
    """Var[T] against n_opt, one line per γ ("every completion" drawn at the right end)."""
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for gamma in dict.fromkeys(r["gamma"] for r in report["runs"]):
        rows = [r for r in report["runs"] if r["gamma"] == gamma]
        ticks = [_label(r["n_opt"]).replace("$n_{opt}$ = ", "") for r in rows]
        ax.plot(
            range(len(rows)),
            [r["makespan_variance_s2"] for r in rows],
            marker="o",
            label=f"γ = {gamma}",
        )
        ax.set_xticks(range(len(rows)), ticks, fontsize=8)
    ax.set_xlabel("$n_{opt}$")
    ax.set_ylabel("Var[T] [s²]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path, report["seed"], "makespan variance against n_opt")
