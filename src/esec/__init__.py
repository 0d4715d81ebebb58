"""esec: Enriched Semantic Event Chains (Ziaeetabar, Göttingen 2019).

Which manipulation does a hand perform, known as early as possible, from how tracked
objects relate in space and time. The pipeline, and the names of this namespace for it:

1. Read a recording (``esec.recording/1``): ``read_recording``, ``read_recording_checked``
   (with plausibility warnings), ``read_dataset``; or build one from arrays with
   ``recording_from_boxes`` / ``recording_from_points`` (``check_recording`` gives the same
   plausibility warnings: millimetres, a wrong up axis, times unlike ``fps``);
   ``simulate_action`` makes one.
2. Relations per frame and pair (touch, static, dynamic), roles, then the event chain:
   ``chain_from_recording`` (batch) or ``ChainBuilder`` (one ``Frame`` at a time);
   ``sec_from_chain`` keeps the touch rows. Thresholds: ``Params`` (the thesis' rules),
   ``default_params()`` (the ``robust`` profile every command and function uses).
3. Compare chains: ``similarity`` / ``similarity_matrix`` (percent; ``alignment="dtw"`` as
   every command, ``"position"`` the thesis' eq. 3-5); ``load_library`` the 35 ideal chains.
4. Recognise and predict: ``chain_method("esec")`` (or ``"sec"``; ``HMMMethod``), fitted on
   ``samples_from_dataset(folder)`` (or labelled recordings); ``.classification(x)`` and
   ``.predict_early(x)`` (a ``Prediction``) of a recording, labelled or not, or of its
   ``query_from_recording``; ``FramePredictor`` decides live, frame by frame
   (``FrameBelief``, ``Decision``). A fitted method pickles (the same esec version).
5. Errors are ``EsecError`` subclasses: one message naming the file and the place.

Example::

    rec = esec.read_recording("my_put.json")
    chain = esec.chain_from_recording(rec)
    print(chain.to_table())

The detail of each name is in its own documentation (``help(esec.ChainBuilder)``) and in
its module (``esec.compare``, ``esec.learn``, ...); the README has a walk-through.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# Public name -> the module that defines it.
_HOME: dict[str, str] = {
    # recordings
    "Frame": "esec.recording",
    "ObjectInfo": "esec.recording",
    "Recording": "esec.recording",
    "read_dataset": "esec.recording",
    "read_recording": "esec.recording",
    "recording_from_boxes": "esec.recording",
    "recording_from_points": "esec.recording",
    "write_recording": "esec.recording",
    "PlausibilityWarning": "esec.recording.plausibility",
    "read_recording_checked": "esec.recording.plausibility",
    "check_recording": "esec.recording.plausibility",
    # parameters
    "PROFILES": "esec.params",
    "Params": "esec.params",
    "default_params": "esec.params",
    # chains
    "Chain": "esec.chain",
    "ChainBuilder": "esec.chain",
    "Extraction": "esec.chain",
    "chain_from_json": "esec.chain",
    "chain_from_recording": "esec.chain",
    "extraction_from_recording": "esec.chain",
    "sec_from_chain": "esec.chain",
    "Aspect": "esec.symbols",
    "Symbol": "esec.symbols",
    # comparing chains, the library of ideal chains
    "similarity": "esec.compare",
    "similarity_matrix": "esec.compare",
    "LibraryAction": "esec.library",
    "library_chains": "esec.library",
    "load_library": "esec.library",
    # recognition and prediction
    "ChainClassifier": "esec.learn.classify",
    "ChainMethod": "esec.learn.chain_method",
    "chain_method": "esec.learn.registry",
    "HMMClassifier": "esec.baselines.hmm",
    "HMMMethod": "esec.baselines.hmm",
    "Sample": "esec.learn.samples",
    "sample_from_recording": "esec.learn.samples",
    "query_from_recording": "esec.learn.samples",
    "samples_from_dataset": "esec.learn.samples",
    "FramePredictor": "esec.learn.stream",
    "FrameBelief": "esec.learn.stream",
    "Prediction": "esec.learn.predict",
    "Belief": "esec.learn.predict",
    "Decision": "esec.learn.predict",
    # simulated recordings
    "simulate_action": "esec.sim",
    "simulate_dataset": "esec.sim",
    # errors
    "ChainError": "esec.errors",
    "DatasetError": "esec.errors",
    "EsecError": "esec.errors",
    "ParameterError": "esec.errors",
    "RecordingError": "esec.errors",
}

__all__ = [
    "PROFILES",
    "Aspect",
    "Belief",
    "Chain",
    "ChainBuilder",
    "ChainClassifier",
    "ChainError",
    "ChainMethod",
    "DatasetError",
    "Decision",
    "EsecError",
    "Extraction",
    "Frame",
    "FrameBelief",
    "FramePredictor",
    "HMMClassifier",
    "HMMMethod",
    "LibraryAction",
    "ObjectInfo",
    "ParameterError",
    "Params",
    "PlausibilityWarning",
    "Prediction",
    "Recording",
    "RecordingError",
    "Sample",
    "Symbol",
    "__version__",
    "chain_from_json",
    "chain_from_recording",
    "chain_method",
    "check_recording",
    "default_params",
    "extraction_from_recording",
    "library_chains",
    "load_library",
    "query_from_recording",
    "read_dataset",
    "read_recording",
    "read_recording_checked",
    "recording_from_boxes",
    "recording_from_points",
    "sample_from_recording",
    "samples_from_dataset",
    "sec_from_chain",
    "similarity",
    "similarity_matrix",
    "simulate_action",
    "simulate_dataset",
    "write_recording",
]

if TYPE_CHECKING:  # what static checkers see; at run time the names load lazily
    from esec.baselines.hmm import HMMClassifier, HMMMethod
    from esec.chain import (
        Chain,
        ChainBuilder,
        Extraction,
        chain_from_json,
        chain_from_recording,
        extraction_from_recording,
        sec_from_chain,
    )
    from esec.compare import similarity, similarity_matrix
    from esec.errors import ChainError, DatasetError, EsecError, ParameterError, RecordingError
    from esec.learn.chain_method import ChainMethod
    from esec.learn.classify import ChainClassifier
    from esec.learn.predict import Belief, Decision, Prediction
    from esec.learn.registry import chain_method
    from esec.learn.samples import (
        Sample,
        query_from_recording,
        sample_from_recording,
        samples_from_dataset,
    )
    from esec.learn.stream import FrameBelief, FramePredictor
    from esec.library import LibraryAction, library_chains, load_library
    from esec.params import PROFILES, Params, default_params
    from esec.recording import (
        Frame,
        ObjectInfo,
        Recording,
        read_dataset,
        read_recording,
        recording_from_boxes,
        recording_from_points,
        write_recording,
    )
    from esec.recording.plausibility import (
        PlausibilityWarning,
        check_recording,
        read_recording_checked,
    )
    from esec.sim import simulate_action, simulate_dataset
    from esec.symbols import Aspect, Symbol


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'esec' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
