"""docs/experiments/grammar-denoising.md: grammar denoising against the noise-free twins of
esec's simulated scenes (the thesis' Table 2 analogue), and what it does to accuracy.

For every seed of ``--seeds`` and style a and b, simulates (through the CLI) the same scenes
without noise, with noise low and with noise high (``esec simulate --per-class N --seed S
--style X --noise none|low|high``: the same seed gives each noisy scene its clean twin), then
runs, each through its command:

- ``esec noise --clean .../none --noisy .../low|high --json``: false events detected and
  corrected, cell-frames unlike the clean twin before and after (grammar out of fold);
- ``esec evaluate DIR --cv 5 --method esec,sec --denoise none,greedy,viterbi --rule thesis
  --json`` on every folder, the clean twins included: cross-validated accuracy;
- ``python benchmarks/denoise_bounds.py --clean .../none --noisy .../low|high --json``: what
  an event-level correction could do at best (clean events missed, oracle accuracy).

Results are kept in ``DATA/results`` with a digest of the library's source and reused while
it is unchanged (a changed library measures again); scenes are kept in ``DATA/sim<seed>``
with a digest of the simulator's source (a changed simulator is refused: use another
``--data``). Writes the page (``--out``) with every figure and the verdict on each target of
the page, and prints where it wrote. Usage::

    python benchmarks/denoise_report.py --data /tmp/esec-denoise [--per-class 10]
        [--seeds 0,1] [--jobs 1] [--out docs/experiments/grammar-denoising.md]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import subprocess
import sys
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from esec import thesis
from esec.params import DEFAULT_PROFILE, default_params

_ROOT = Path(__file__).resolve().parent.parent
_STYLES = ("a", "b")
_NOISES = ("none", "low", "high")
_DENOISERS = ("greedy", "viterbi")
_METHODS = ("esec", "sec")
_BOUND_ROWS = ("as extracted", "clean twins", "oracle, train and test",
               "oracle, test chains only", "clean test chain, training as extracted")
#: Targets of the page: share of detected false events corrected at noise low, and the
#: most a denoiser may lower cross-validated accuracy (points).
_CORRECTED_TARGET = 0.64
_LOWER_LIMIT = 1.0


def _digest(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(folder.rglob("*.py")):
        h.update(str(f.relative_to(folder)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _commit() -> str:
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(_ROOT), *args], capture_output=True,
                              text=True, check=False).stdout.strip()
    dirty = git("status", "--porcelain", "--", "src", "benchmarks")
    return git("rev-parse", "--short", "HEAD") + (" + uncommitted changes" if dirty else "")


def _run(cmd: Sequence[str], cwd: Path) -> str:
    got = subprocess.run(["nice", "-n", "10", *cmd], cwd=cwd, capture_output=True, text=True,
                         check=False)
    if got.returncode != 0:
        sys.exit(f"denoise_report: {' '.join(cmd)} failed ({got.returncode}): "
                 f"{got.stderr.strip().splitlines()[-1:] or ''}")
    return got.stdout


def _esec(*args: str) -> list[str]:
    return [sys.executable, "-m", "esec", *args]


def _simulate(data: Path, seed: int, per_class: int) -> None:
    stamp = data / f"sim{seed}" / "simulator.txt"
    want = f"{_digest(_ROOT / 'src' / 'esec' / 'sim')} per-class {per_class}"
    if stamp.exists():
        if stamp.read_text().strip() != want:
            sys.exit(f"denoise_report: {stamp.parent} was simulated by another simulator or "
                     f"size ({stamp.read_text().strip()} != {want}); use another --data")
        return
    for style in _STYLES:
        for noise in _NOISES:
            out = data / f"sim{seed}" / style / noise
            if out.exists():
                sys.exit(f"denoise_report: {out} exists without {stamp.name}; use another "
                         f"--data")
            print(f"simulating {out}", file=sys.stderr)
            out.parent.mkdir(parents=True, exist_ok=True)  # simulate makes only --out
            _run(_esec("simulate", "--out", str(out), "--per-class", str(per_class),
                       "--seed", str(seed), "--style", style, "--noise", noise), data)
    stamp.write_text(want + "\n")


def _cached(data: Path, name: str, cmd: list[str], library: str) -> Any:
    """The stored result of ``cmd`` when it was run on this library, else None."""
    path = data / "results" / f"{name}.json"
    if path.exists():
        doc = json.loads(path.read_text())
        if doc.get("library") == library and doc.get("command") == cmd:
            return doc["result"]
    return None


def _compute(data: Path, name: str, cmd: list[str], library: str) -> Any:
    print(f"running {' '.join(cmd[2:] if cmd[0] == sys.executable else cmd)}", file=sys.stderr)
    result = json.loads(_run(cmd, data))
    path = data / "results" / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"library": library, "command": cmd, "result": result}))
    return result


def _measure(data: Path, seeds: Sequence[int], library: str, jobs: int) -> dict[str, Any]:
    bounds_py = str(_ROOT / "benchmarks" / "denoise_bounds.py")
    todo: list[tuple[str, str, str, list[str]]] = []  # (kind, key, file name, command)
    for seed in seeds:
        for style in _STYLES:
            for noise in _NOISES:
                key = f"{seed}/{style}/{noise}"
                folder = f"sim{seed}/{style}/{noise}"
                todo.append(("evaluate", key, f"evaluate-{seed}-{style}-{noise}", _esec(
                    "evaluate", folder, "--cv", "5", "--method", ",".join(_METHODS),
                    "--denoise", "none," + ",".join(_DENOISERS), "--rule", "thesis",
                    "--workers", "1", "--json")))
                if noise == "none":
                    continue
                clean = f"sim{seed}/{style}/none"
                todo.append(("noise", key, f"noise-{seed}-{style}-{noise}", _esec(
                    "noise", "--clean", clean, "--noisy", folder, "--denoise",
                    ",".join(_DENOISERS), "--workers", "1", "--json")))
                todo.append(("bounds", key, f"bounds-{seed}-{style}-{noise}", [
                    sys.executable, bounds_py, "--clean", clean, "--noisy", folder, "--json"]))
    out: dict[str, Any] = {"noise": {}, "evaluate": {}, "bounds": {}}
    missing = []
    for kind, key, name, cmd in todo:
        got = _cached(data, name, cmd, library)
        if got is None:
            missing.append((kind, key, name, cmd))
        else:
            out[kind][key] = got
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        done = pool.map(lambda t: _compute(data, t[2], t[3], library), missing)
        for (kind, key, _, _), got in zip(missing, done, strict=True):
            out[kind][key] = got
    return out


# The page --------------------------------------------------------------------------------

def _pct(num: int, den: int) -> str:
    return f"{100 * num / den:.1f} % ({num} of {den})" if den else f"– (0 of {den})"


def _acc(ev: dict[str, Any], method: str) -> float:
    return 100.0 * float(ev["methods"][method]["accuracy"])


def _same_rates(r: dict[str, Any]) -> bool:
    """Whether greedy and Viterbi give the same noise figures on every set."""
    drop = ("per_class",)
    return all({k: v for k, v in doc["methods"]["greedy"].items() if k not in drop}
               == {k: v for k, v in doc["methods"]["viterbi"].items() if k not in drop}
               for doc in r.values())


def _noise_table(m: dict[str, Any], seed: int, denoisers: Sequence[str]) -> list[str]:
    rows = ["| style | noise | denoiser | events | false events | detected | corrected (of "
            "detected) | true events rejected | cell-frames unlike clean: before → after | "
            "fixed / broken |", "| --- " * 10 + "|"]
    for style in _STYLES:
        for noise in _NOISES[1:]:
            for d in denoisers:
                r = m["noise"][f"{seed}/{style}/{noise}"]["methods"][d]
                rows.append(
                    f"| {style} | {noise} | {d} | {r['events']} | {r['false_events']} | "
                    f"{_pct(r['detected'], r['false_events'])} | "
                    f"{_pct(r['corrected'], r['detected'])} | {r['false_alarms']} | "
                    f"{r['wrong_frames_before']} → {r['wrong_frames_after']} | "
                    f"{r['frames_fixed']} / {r['frames_broken']} |")
    t2 = thesis.TABLE_2
    rows.append(f"| thesis (MANIAC, Table 2) | – | greedy | – | {t2.false_events} | "
                f"{t2.detection_rate:.2f} % | {t2.correction_rate:.2f} % | 0 (FPR "
                f"{t2.false_positive_rate:g} %) | – | – |")
    return rows


def _cv_table(m: dict[str, Any], seed: int) -> list[str]:
    cols = [f"{meth}{'' if d == 'none' else '+' + d}" for meth in _METHODS
            for d in ("none", *_DENOISERS)]
    rows = ["| style | noise | " + " | ".join(cols) + " |", "| --- " * (2 + len(cols)) + "|"]
    for noise in (*_NOISES[1:], "none"):
        for style in _STYLES:
            ev = m["evaluate"][f"{seed}/{style}/{noise}"]
            name = "none (clean twins)" if noise == "none" else noise
            rows.append(f"| {style} | {name} | " + " | ".join(
                f"{_acc(ev, c.replace('+none', '')):.1f}" for c in cols) + " |")
    return rows


def _changes(m: dict[str, Any], seed: int) -> list[str]:
    """Recordings (split) whose label a denoiser changes, lost and won, per set."""
    out = []
    for style in _STYLES:
        for noise in _NOISES:
            ev = m["evaluate"][f"{seed}/{style}/{noise}"]["methods"]
            for meth in _METHODS:
                base = {(r["recording"], r["split"]): r for r in ev[meth]["recordings"]}
                for d in _DENOISERS:
                    lost: list[str] = []
                    won: list[str] = []
                    other: list[str] = []
                    for r in ev[f"{meth}+{d}"]["recordings"]:
                        b = base[(r["recording"], r["split"])]
                        if b["label"] == r["label"]:
                            continue
                        name = Path(r["recording"]).stem
                        text = f"{name} (split {r['split']}) {b['label']} → {r['label']}"
                        (won if r["label"] == r["true_label"] else
                         lost if b["label"] == r["true_label"] else other).append(text)
                    if lost or won or other:
                        out.append(f"- {style} {noise}, {meth}+{d}: " + "; ".join(
                            [*(f"lost {t}" for t in lost), *(f"won {t}" for t in won),
                             *(f"wrong either way {t}" for t in other)]))
    return out or ["- none"]


def _bounds_table(m: dict[str, Any], seeds: Sequence[int]) -> list[str]:
    rows = ["| seed | style | noise | false events | clean events missed | " + " | ".join(
        _BOUND_ROWS) + " |", "| --- " * (5 + len(_BOUND_ROWS)) + "|"]
    for seed in seeds:
        for style in _STYLES:
            for noise in _NOISES[1:]:
                b = m["bounds"][f"{seed}/{style}/{noise}"]
                acc = b["accuracy"]
                rows.append(f"| {seed} | {style} | {noise} | {b['counts']['false events']} | "
                            f"{b['counts']['clean events missed']} | " + " | ".join(
                                f"{acc[k][0]:.1f} / {acc[k][1]:.1f}" for k in _BOUND_ROWS)
                            + " |")
    return rows


def _frames_table(m: dict[str, Any], seeds: Sequence[int]) -> list[str]:
    keys = ("cell-frames as extracted", "of those, inside true columns",
            "cell-frames, false events rejected",
            "cell-frames, false events -> nearest clean column")
    rows = ["| seed | style | noise | " + " | ".join(keys) + " |",
            "| --- " * (3 + len(keys)) + "|"]
    for seed in seeds:
        for style in _STYLES:
            for noise in _NOISES[1:]:
                c = m["bounds"][f"{seed}/{style}/{noise}"]["counts"]
                rows.append(f"| {seed} | {style} | {noise} | "
                            + " | ".join(str(c[k]) for k in keys) + " |")
    return rows


def _verdicts(m: dict[str, Any], seeds: Sequence[int]) -> list[str]:
    out = []
    # (1) corrected of detected at noise low, pooled over the styles, per seed and denoiser.
    parts, met = [], True
    for seed in seeds:
        for d in _DENOISERS:
            det = sum(m["noise"][f"{seed}/{s}/low"]["methods"][d]["detected"] for s in _STYLES)
            cor = sum(m["noise"][f"{seed}/{s}/low"]["methods"][d]["corrected"] for s in _STYLES)
            met &= det > 0 and cor / det >= _CORRECTED_TARGET
            parts.append(f"seed {seed} {d} {_pct(cor, det)}")
    out.append(f"- Noise low, at least {100 * _CORRECTED_TARGET:.0f} % of the detected false "
               f"events corrected (styles pooled): {'met' if met else 'NOT met'} — "
               + ", ".join(parts) + ".")
    # (2) denoised chains closer to the clean ones.
    closer, sets, worse = 0, 0, []
    for seed in seeds:
        for s in _STYLES:
            for n in _NOISES[1:]:
                for d in _DENOISERS:
                    r = m["noise"][f"{seed}/{s}/{n}"]["methods"][d]
                    sets += 1
                    delta = r["wrong_frames_after"] - r["wrong_frames_before"]
                    if delta < 0:
                        closer += 1
                    else:
                        worse.append(f"seed {seed} {s} {n} {d} {delta:+d}")
    out.append(f"- Denoised chains closer to the clean ones (fewer differing cell-frames): "
               f"{'met' if not worse else 'NOT met'} — closer in {closer} of {sets} (seed, "
               f"style, noise, denoiser) sets" + (f"; not in {', '.join(worse)}" if worse
                                                  else "") + ".")
    # (3) never lower accuracy by more than one point; (4) raise it at noise high.
    low: list[str] = []
    high_up: list[str] = []
    high_not: list[str] = []
    for seed in seeds:
        for s in _STYLES:
            for n in _NOISES:
                ev = m["evaluate"][f"{seed}/{s}/{n}"]
                for meth in _METHODS:
                    for d in _DENOISERS:
                        a, b = _acc(ev, meth), _acc(ev, f"{meth}+{d}")
                        tag = f"seed {seed} {s} {n} {meth}+{d} {a:.1f} → {b:.1f}"
                        if b < a - _LOWER_LIMIT - 1e-9:
                            low.append(tag)
                        if n == "high":
                            (high_up if b > a + 1e-9 else high_not).append(tag)
    n_sets = len(seeds) * len(_STYLES) * len(_NOISES) * len(_METHODS) * len(_DENOISERS)
    out.append(f"- Denoising never lowers cross-validated accuracy by more than "
               f"{_LOWER_LIMIT:g} point: {'met' if not low else 'NOT met'} "
               f"({n_sets - len(low)} of {n_sets} (seed, style, noise, method, denoiser) "
               f"figures)" + (f"; lower in {'; '.join(low)}" if low else "") + ".")
    out.append(f"- Denoising raises accuracy at noise high: "
               f"{'met' if not high_not else 'NOT met'} — raised in {len(high_up)} of "
               f"{len(high_up) + len(high_not)}" + (f" ({'; '.join(high_up)})" if high_up else "")
               + (f"; not in {'; '.join(high_not)}" if high_not else "") + ".")
    return out


def _room(m: dict[str, Any], seeds: Sequence[int]) -> list[str]:
    """What the bounds say about raising accuracy at noise high, per method."""
    out = []
    for k, meth in enumerate(("ESEC", "SEC")):
        none_room, parts = 0, []
        for seed in seeds:
            for s in _STYLES:
                b = m["bounds"][f"{seed}/{s}/high"]
                acc = b["accuracy"]
                ex, twin, orc = (acc[r][k] for r in ("as extracted", "clean twins",
                                                     "oracle, train and test"))
                none_room += twin <= ex
                parts.append(f"seed {seed} {s}: {ex:.1f} as extracted, {twin:.1f} clean "
                             f"twins ({twin - ex:+.1f}), {orc:.1f} oracle")
        out.append(f"- {meth} at noise high: the clean twins classify no better than the "
                   f"noisy chains in {none_room} of {len(parts)} sets — " + "; ".join(parts)
                   + ".")
    missed = ", ".join(
        f"seed {seed} {s} {m['bounds'][f'{seed}/{s}/high']['counts']['clean events missed']}"
        for seed in seeds for s in _STYLES)
    out.append(f"- Clean events the noisy chains never show at noise high: {missed}.")
    return out


def page(m: dict[str, Any], data: Path, seeds: Sequence[int], per_class: int,
         command: str) -> str:
    p = default_params()
    denoisers = ("greedy",) if _same_rates(m["noise"]) else _DENOISERS
    same = ("Greedy and Viterbi give the same figures on every set, so one row each."
            if denoisers == ("greedy",) else "Greedy and Viterbi differ: a row each.")
    lines = [
        "# Grammar denoising against the noise-free twins (cf. thesis Table 2)",
        "",
        f"Generated by `{command}` on main {_commit()} "
        f"({_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} UTC); every figure below is computed "
        "by it from the commands it names (results kept in the data folder).",
        "",
        "Denoising (`esec.denoise`) with the grammar learned from the noisy training chains "
        "and the library as prior, in this order: tracker drop-outs are undone (a pair that "
        f"is (A, A, A) for at most `Params.denoise_dropout_units` = {p.denoise_dropout_units:g} "
        f"units of `Params.denoise_event_seconds` = {p.denoise_event_seconds:g} s between two "
        "sightings of its objects in the same relations keeps them; one whose relations "
        "changed while unseen is left as observed); pairs that break eq. 13 "
        "take a neighbour's triple; a column one cell from a column that the training chains "
        "make far more often is replaced by it as a whole (the event vocabulary, "
        f"`Params.denoise_vocabulary_ratio` = {p.denoise_vocabulary_ratio:g} nats per unit of "
        "duration); then the event-level decoder keeps each column or replaces it by the last "
        "kept one, rejecting only when that beats keeping by `Params.denoise_margin` "
        f"({p.denoise_margin:g} nats), never in favour of a column with U where the rejected "
        "one has none, nor a column that at least `Params.denoise_keep_seen` = "
        f"{p.denoise_keep_seen:g} columns of the other training chains hold. In "
        "cross-validation a whole recording is classified on "
        "both readings: the similarities of the denoised chain to the denoised training "
        "chains and of the observed chain to the observed ones are averaged "
        f"(`Params.denoise_observed_weight` = {p.denoise_observed_weight:g}), and a tie is "
        "broken by the observed chains. Reasons and history: `docs/spec-notes.md`, "
        "\"Denoising\".",
        "",
        f"Data: esec's simulator and the default profile ({DEFAULT_PROFILE}), "
        f"{per_class} scenes per class of the ten actions, seed{'s' if len(seeds) > 1 else ''} "
        f"{', '.join(map(str, seeds))}, each style on its own (the same seed gives each noisy "
        f"scene its clean twin; here in {data}):",
        "",
        *(f"    esec simulate --out sim{seeds[0]}/a/{n:<4} --per-class {per_class} --seed "
          f"{seeds[0]} --style a --noise {n}" for n in _NOISES),
        "    (the same with --style b"
        + "".join(f", and with --seed {s} into sim{s}/..." for s in seeds[1:]) + ")",
        "    esec noise --clean sim0/a/none --noisy sim0/a/low --denoise greedy,viterbi --json",
        "    esec evaluate sim0/a/low --cv 5 --method esec,sec --denoise none,greedy,viterbi "
        "--rule thesis --json",
        "    python benchmarks/denoise_bounds.py --clean sim0/a/none --noisy sim0/a/low --json",
        "    (each for every folder: evaluate on the clean twins too)",
        "",
        "`esec noise` denoises each recording with the grammar learned from the noisy chains "
        "of the other four folds (recording i in fold i mod 5), never from itself or a clean "
        "chain. Detected: false events (noisy columns no column of the clean twin holds) the "
        "denoiser changed; corrected: of those, the ones that became a column of the clean "
        "twin; true events rejected: columns of the clean twin the denoiser changed; "
        "cell-frames fixed / broken: cells of a frame unlike the clean twin that denoising "
        f"made like it, and the other way round. {same}",
        "",
    ]
    for seed in seeds:
        lines += [f"### Seed {seed}", ""]
        lines += _noise_table(m, seed, denoisers)
        low = [m["noise"][f"{seed}/{s}/low"]["methods"]["greedy"] for s in _STYLES]
        high = [m["noise"][f"{seed}/{s}/high"]["methods"]["greedy"] for s in _STYLES]
        pooled_low = _pct(sum(r["corrected"] for r in low), sum(r["detected"] for r in low))
        pooled_high = _pct(sum(r["corrected"] for r in high), sum(r["detected"] for r in high))
        tests = m["evaluate"][f"{seed}/a/low"]["tests"]
        lines += ["", f"Pooled (greedy): noise low {pooled_low} "
                  f"of the detected false events corrected, noise high {pooled_high}; "
                  f"of the false events, one cell from a clean column: " + ", ".join(
                      f"{s} {n} {r['one_cell']} of {r['false_events']}"
                      for s in _STYLES for n in _NOISES[1:]
                      for r in [m['noise'][f'{seed}/{s}/{n}']['methods']['greedy']]) + ".", ""]
        lines += [f"Cross-validated whole-recording accuracy, % ({tests} test recordings per "
                  "cell: 2/3 of each class trains, 5 repetitions; `--rule thesis` "
                  "only spares the calibration). The `none` rows are the clean twins, on the "
                  "same splits:", ""]
        lines += _cv_table(m, seed)
        lines += ["", "Recordings whose label denoising changes (against the same method "
                  "without denoising, same split):", ""]
        lines += _changes(m, seed)
        lines.append("")
    lines += [
        "### What a denoiser could do at best",
        "",
        "`python benchmarks/denoise_bounds.py` on the same data: the clean columns the noisy "
        "chains miss, and `--cv 5` accuracy (the same splits; ESEC / SEC, %) with the chains "
        "as extracted, the clean twins, an oracle that replaces every false event by the "
        "nearest column of the recording's own clean twin (on training and test chains, or "
        "on the test chains only), and the clean twin as test chain among training chains "
        "as extracted:",
        "",
    ]
    lines += _bounds_table(m, seeds)
    lines += ["", "Cell-frames unlike the clean twins as extracted, how many of them lie "
              "inside true columns (timing: a true event starting earlier or later), if every "
              "false event were rejected (the column before instead) and with the oracle:", ""]
    lines += _frames_table(m, seeds)
    lines += ["", "### What this shows", ""]
    lines += _verdicts(m, seeds)
    lines += ["", "Room for raising accuracy at noise high (ESEC / SEC, `--cv 5`, the same "
              "splits; a denoiser that made every chain its clean twin would score the clean "
              "twins' figure):", ""]
    lines += _room(m, seeds)
    lines += [
        "",
        "A column-level correction can at best turn each false event into the right clean "
        "column: the oracle row. Where it does not raise the ESEC above the chains as "
        "extracted, no correction of observed columns can; what separates the clean twins "
        "from the noisy chains then lies in the clean events the noisy chains never show "
        "and in timing (spec-notes, \"Denoising\", \"What the chains allow at best\").",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--data", type=Path, required=True,
                    help="folder for the scenes and the results (created)")
    ap.add_argument("--per-class", type=int, default=10)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--jobs", type=int, default=1, help="commands run at once (default 1)")
    ap.add_argument("--out", type=Path, default=_ROOT / "docs/experiments/grammar-denoising.md")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    data = a.data.resolve()
    data.mkdir(parents=True, exist_ok=True)
    for seed in seeds:
        _simulate(data, seed, a.per_class)
    m = _measure(data, seeds, _digest(_ROOT / "src" / "esec"), a.jobs)
    command = (f"python benchmarks/denoise_report.py --data {a.data} --per-class "
               f"{a.per_class} --seeds {a.seeds}")
    a.out.write_text(page(m, a.data, seeds, a.per_class, command))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
