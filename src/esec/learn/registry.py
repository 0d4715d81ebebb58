"""The recognition methods by name: one explicit table, no registration on import.

``esec`` and ``sec`` are the chain methods (thesis §4.9-4.10, optionally denoised);
``hmm`` is the object-free baseline of thesis App. B (:mod:`esec.baselines.hmm`, imported
only when asked for, since it needs hmmlearn and dtaidistance)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from esec.compare import check_alignment
from esec.denoise import check_denoiser
from esec.errors import ParameterError
from esec.learn.chain_method import ChainMethod
from esec.learn.predict import check_rule
from esec.learn.recogniser import Recogniser
from esec.params import Params

__all__ = ["METHODS", "MethodSpec", "chain_method", "method_factory"]


def _esec(denoise: str, params: Params | None, rule: str, target: float,
          alignment: str = "dtw") -> Recogniser:
    return ChainMethod(sec=False, denoise=denoise, params=params, rule=rule,
                       target_precision=target, alignment=alignment)


def _sec(denoise: str, params: Params | None, rule: str, target: float,
         alignment: str = "dtw") -> Recogniser:
    return ChainMethod(sec=True, denoise=denoise, params=params, rule=rule,
                       target_precision=target, alignment=alignment)


def _hmm(denoise: str, params: Params | None, rule: str, target: float,
         alignment: str = "dtw") -> Recogniser:
    from esec.baselines.hmm import HMMClassifier, HMMMethod

    return HMMMethod(HMMClassifier(params=params))


@dataclass(frozen=True)
class MethodSpec:
    """A named method: how to build an unfitted one (from a denoiser, the parameters, the
    prediction rule, its target precision and the column alignment), whether it takes a
    denoiser, and whether it
    has the chain methods' prediction rules (the HMM predicts by its own window)."""

    name: str
    summary: str
    denoisable: bool
    # (denoiser, params, rule, target precision[, alignment])
    build: Callable[..., Recogniser]
    has_rule: bool = True


#: Every recognition method, by name.
METHODS: Mapping[str, MethodSpec] = MappingProxyType({
    "esec": MethodSpec("esec", "nearest ESEC (thesis §4.9-4.10)", True, _esec),
    "sec": MethodSpec("sec", "nearest SEC, touch rows only (thesis §4.7)", True, _sec),
    "hmm": MethodSpec("hmm", "hand-trajectory HMMs (thesis App. B)", False, _hmm, False),
})


def method_factory(
    name: str, denoise: str = "none", params: Params | None = None,
    rule: str = "calibrated", target_precision: float = 0.95, alignment: str = "dtw",
) -> Callable[[], Recogniser]:
    """A factory of unfitted ``name`` methods (checked now, so that a wrong name,
    denoiser, rule or alignment fails before any work); ``rule`` and ``alignment`` apply
    to esec and sec."""
    spec = METHODS.get(name)
    if spec is None:
        raise ParameterError(
            f"method: expected one of {', '.join(sorted(METHODS))}, got {name!r}"
        )
    check_denoiser(denoise)
    if denoise != "none" and not spec.denoisable:
        raise ParameterError(f"method {name}: takes no denoiser, got {denoise!r}")
    check_rule(rule)
    check_alignment(alignment)
    return lambda: spec.build(denoise, params, rule, target_precision, alignment)


def chain_method(
    name: str, denoise: str = "none", params: Params | None = None,
    rule: str = "calibrated", target_precision: float = 0.95, alignment: str = "dtw",
) -> ChainMethod:
    """An unfitted ESEC or SEC method (``params`` carries the thesis rule's thresholds;
    ``rule`` the prediction rule: calibrated or thesis; ``alignment`` the column pairing:
    dtw or position, the thesis' eq. 3-5)."""
    if name not in ("esec", "sec"):
        raise ParameterError(f"method: expected esec or sec, got {name!r}")
    check_denoiser(denoise)
    check_rule(rule)
    check_alignment(alignment)
    return ChainMethod(sec=name == "sec", denoise=denoise, params=params, rule=rule,
                       target_precision=target_precision, alignment=alignment)
