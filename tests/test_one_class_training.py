"""Training data of one class is said (newuser6: --train pointed at a class folder named
that class, early and sure, for every recording)."""

from __future__ import annotations

from pathlib import Path

import pytest

from esec.cli import main
from esec.sim import simulate_dataset


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("one")
    simulate_dataset(root, 3, seed=4, noise="none", actions=("push", "put_on_top"),
                     show_progress=False)
    return root


@pytest.mark.parametrize("command", ["classify", "predict"])
def test_training_on_one_class_is_warned(data: Path, command: str,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    query = str(sorted((data / "put_on_top").iterdir())[0])
    assert main([command, query, "--train", str(data / "push")]) == 0
    err = capsys.readouterr().err
    assert "one class only (push)" in err and "folder that holds the class folders" in err
    # Not vacuous: the folder of both classes is no warning.
    assert main([command, query, "--train", str(data)]) == 0
    assert "one class only" not in capsys.readouterr().err
