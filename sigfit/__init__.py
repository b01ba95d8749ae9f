"""Energy signatures g(d) = ψ1·exp(ψ2·d) + ψ3·exp(ψ4·d) of robot moves (thesis §3.2).

Operations of a program (:func:`operations`) → sweeps of one motion parameter
(:func:`sweep_operation`) → fits (:func:`fit_exp2`) → :class:`Signature` → a
:class:`SignatureLibrary` (HDF5 + JSON), made in batch by :func:`sigfit.batch.run_batch`.
"""

from robots.lazy import lazy_exports

_EXPORTS = {
    "BatchResult": "sigfit.batch",
    "run_batch": "sigfit.batch",
    "ParameterComparison": "sigfit.comparison",
    "compare_parameters": "sigfit.comparison",
    "FitError": "sigfit.errors",
    "LibraryError": "sigfit.errors",
    "RangeError": "sigfit.errors",
    "SigfitError": "sigfit.errors",
    "SweepError": "sigfit.errors",
    "PlannedPoint": "sigfit.evaluator",
    "PointEnergy": "sigfit.evaluator",
    "PointEvaluator": "sigfit.evaluator",
    "derive_seed": "sigfit.evaluator",
    "FitResult": "sigfit.fit",
    "QualityBar": "sigfit.fit",
    "exp2_denergy_dd": "sigfit.fit",
    "exp2_energy_j": "sigfit.fit",
    "fit_exp2": "sigfit.fit",
    "JournalEntry": "sigfit.journal",
    "SignatureLibrary": "sigfit.library",
    "SweepNote": "sigfit.library",
    "PARAMETER_UNITS": "sigfit.operation",
    "PARAMETERS": "sigfit.operation",
    "Operation": "sigfit.operation",
    "operations": "sigfit.operation",
    "PeakPower": "sigfit.peak",
    "fit_peak": "sigfit.peak",
    "PipelineEvaluator": "sigfit.pipeline",
    "Signature": "sigfit.signature",
    "SignatureQualityWarning": "sigfit.signature",
    "Sweep": "sigfit.sweep",
    "sweep_operation": "sigfit.sweep",
    "SyntheticEvaluator": "sigfit.synthetic",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)


def __dir__() -> list[str]:
    return __all__
