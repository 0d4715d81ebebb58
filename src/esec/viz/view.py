"""``esec view``'s work: a recording file (and optionally a training folder) to a page."""

from __future__ import annotations

from pathlib import Path

from esec.chain import chain_from_recording
from esec.params import Params
from esec.recording import Recording, read_recording
from esec.viz.page import viewer_page, viewer_payload
from esec.viz.predict import timed_prediction, train_classifier

__all__ = ["view_page"]


def view_page(
    recording: str | Path | Recording, train: str | Path | None = None,
    params: Params | None = None,
) -> str:
    """The viewer HTML of ``recording`` (a file, or a recording already read): its replay
    and ESEC; with ``train`` (a labelled data set folder) also ESEC's class belief over time
    and its decision moment."""
    rec = recording if isinstance(recording, Recording) else read_recording(recording)
    chain = chain_from_recording(rec, params)
    belief = None
    if train is not None:
        model = train_classifier(train, params)
        belief = timed_prediction(model, rec, chain, params).payload(rec.label)
    return viewer_page(viewer_payload(rec, chain, belief), title=Path(rec.source).name)
