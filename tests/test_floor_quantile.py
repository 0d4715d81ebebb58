"""The calibrated rule's similarity floor is a named parameter (Params.floor_quantile,
--param floor_quantile=Q): a user whose recordings are unlike the training ones can lower
it (newuser6: no option reached it)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import esec
from esec.errors import ParameterError
from esec.learn.samples import sample_from_recording


def test_the_floor_quantile_reaches_the_fitted_floors() -> None:
    params = esec.default_params()
    train = [sample_from_recording(esec.simulate_action(a, 7, index=i, noise="low"), params)
             for a in ("push", "put_on_top", "take_down") for i in range(4)]
    floors = {}
    for q in (0.0, 0.05, 0.5):
        p = dataclasses.replace(params, floor_quantile=q)
        method = esec.chain_method("esec", params=p).fit(train)
        cal = method.predictor_.calibration_
        assert cal is not None
        floors[q] = np.asarray(cal.floors)
    assert np.all(floors[0.0] <= floors[0.05]) and np.all(floors[0.05] <= floors[0.5])
    assert np.any(floors[0.0] < floors[0.5])  # not vacuous: the quantile moves them
    with pytest.raises(ParameterError, match="floor_quantile: expected a fraction in"):
        dataclasses.replace(params, floor_quantile=1.0)


def test_the_similarity_floor_can_be_dropped() -> None:
    # "none": never "unknown" (newuser7: a user's takes unlike the simulated training ones
    # stayed "unknown" at every floor quantile).
    params = esec.default_params()
    train = [sample_from_recording(esec.simulate_action(a, 7, index=i, noise="low"), params)
             for a in ("push", "put_on_top") for i in range(4)]
    untrained = [esec.simulate_action("take_down", 8, index=i, noise="low") for i in range(3)]
    labels = {}
    for floor in ("own", "none"):
        p = dataclasses.replace(params, similarity_floor=floor)
        method = esec.chain_method("esec", params=p).fit(train)
        assert method.predictor_.floor == floor
        labels[floor] = [method.predict_early(r).label for r in untrained]
    assert "unknown" not in labels["none"]
    assert "unknown" in labels["own"]  # not vacuous: the default floor answers it
    with pytest.raises(ParameterError, match="similarity_floor: expected one of own"):
        dataclasses.replace(params, similarity_floor="never")
