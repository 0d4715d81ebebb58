"""The one front door: ``esec`` names the whole public surface, each name is the module's
own object, and ``help(esec)`` shows every one of them."""

from __future__ import annotations

import importlib
import pydoc
import subprocess
import sys

import esec

PUBLIC = [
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


def test_the_public_names_are_pinned() -> None:
    assert esec.__all__ == PUBLIC


def test_every_public_name_is_the_defining_modules_object() -> None:
    for name in esec.__all__:
        if name == "__version__":
            continue
        value = getattr(esec, name)
        home = importlib.import_module(esec._HOME[name])
        assert getattr(home, name) is value, name
    assert "not_a_name" not in dir(esec)


def test_help_shows_the_whole_public_surface() -> None:
    text = pydoc.render_doc(esec, renderer=pydoc.plaintext)
    shown = {line.strip().split("(")[0].split(" = ")[0].removeprefix("class ")
             for line in text.splitlines()}
    missing = [n for n in esec.__all__ if n != "__version__" and n not in shown]
    assert not missing, missing


def test_import_esec_loads_no_pipeline_module() -> None:
    # A fresh interpreter: the CLI imports esec first, so it must stay light.
    code = "import sys, esec; print(sorted(m for m in sys.modules if m.startswith('esec.')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
