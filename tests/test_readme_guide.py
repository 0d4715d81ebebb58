"""The README's first-hour guide runs as written: its recording is valid and warning-free,
every command line in it exits 0, and explain tells what the guide says it tells."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

import esec
from esec.cli import main

README = Path(__file__).parents[1] / "README.md"


def _block(marker: str, lang: str) -> str:
    text = README.read_text(encoding="utf-8")
    m = re.search(rf"<!-- {marker} -->\s*```{lang}\n(.*?)```", text, flags=re.S)
    assert m, f"README has no {lang} block after <!-- {marker} -->"
    return m.group(1)


def test_the_first_hour_guide_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    doc = json.loads(_block("first-hour-recording", "json"))
    Path("my_put.json").write_text(json.dumps(doc))
    lines = [ln.split("#", 1)[0].strip() for ln in _block("first-hour-commands", "sh")
             .splitlines()]
    commands = [shlex.split(ln) for ln in lines if ln]
    assert len(commands) >= 8 and all(c[0] == "esec" for c in commands)
    outputs = {}
    for argv in commands:
        code = main(argv[1:])
        out, err = capsys.readouterr()
        assert code == 0, (argv, err)
        assert "warning" not in err, (argv, err)
        outputs[argv[1] + (" " + argv[-1] if argv[1] == "classify" else "")] = out
    explained = re.findall(r"^column \d+, frame (\d+): (.*)$", outputs["explain"], re.M)
    told = {(int(f), s) for f, s in explained}
    for frame, sentence in ((1, "the hand touches red"), (2, "the hand lifts red off table"),
                            (4, "the hand puts red on blue"), (5, "the hand releases red")):
        assert (frame, sentence) in told, outputs["explain"]
    assert outputs["classify --library"].startswith("my_put.json: put_on_top (84.9% similar; next ")
    # The prose after the commands quotes these two answers.
    assert outputs["classify my_data"].startswith("my_put.json: put_on_top (85.1% similar; next ")
    assert outputs["predict"].startswith("my_put.json: unknown at frame")
    # "unknown" says how far off it was: the most alike class, at the similarity classify
    # printed, and the floor it missed.
    floor = re.search(r"most alike put_on_top, 85\.1% similar against its floor "
                      r"(\d+\.\d)%\)", outputs["predict"])
    assert floor is not None and float(floor.group(1)) > 85.1, outputs["predict"]
    assert outputs["validate"] == "my_put.json: ok (6 frames, 4 objects, 2 fps)\n"
    # ... and the thesis' rule's answer, which the prose quotes as the price of no precision.
    assert main(["predict", "my_put.json", "--train", "my_data", "--rule", "thesis"]) == 0
    thesis = capsys.readouterr().out
    assert thesis.startswith("my_put.json: take_down at frame 0 (event column 1, by similarity)")
    # The guess moved on after that early decision: no "stable from frame" is claimed.
    assert thesis.rstrip().endswith("the running guess ended on put_on_top"), thesis
    assert "take_down at frame 0, wrong" in README.read_text(encoding="utf-8")
    # In Python, the front door's similarity is the figure the command printed, and the
    # thesis' measure by name the README's other figure ("75.9 % by ... eq. 5").
    chain = esec.chain_from_recording(esec.read_recording("my_put.json"))
    ideal = esec.load_library()["put_on_top"].chain
    assert f"{esec.similarity(chain, ideal):.1f}" == "84.9"
    assert f"{esec.similarity(chain, ideal, alignment='position'):.1f}" == "75.9"
    assert "75.9 % by the thesis'" in README.read_text(encoding="utf-8")


def test_the_first_hour_recording_becomes_a_library_file_of_ones_own(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    # Its hand starts in view above the table (ssr H,G Ab in column 1), which the Appendix A
    # start rule of ideal chains refuses; a library file made from a recording is not held
    # to it (spec-notes "Start rule").
    monkeypatch.chdir(tmp_path)
    Path("my_put.json").write_text(json.dumps(json.loads(_block("first-hour-recording",
                                                                "json"))))
    chain = esec.chain_from_recording(esec.read_recording("my_put.json"))
    assert chain.column(0)[esec.chain.ROW_LABELS.index("ssr:H,G")] == "Ab"
    assert main(["extract", "my_put.json", "--esec", "--name", "my_put"]) == 0
    Path("mylib").mkdir()
    Path("mylib/my_put.esec").write_text(capsys.readouterr().out)
    assert main(["classify", "my_put.json", "--library-dir", "mylib"]) == 0
    assert capsys.readouterr().out.startswith("my_put.json: my_put (100.0% similar")
    act = esec.library.action_from_chain(chain, "my_put")
    assert act.chain.equals(chain)
