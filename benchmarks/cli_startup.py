"""Start-up time of the command line: the wall time of ``esec --help`` and ``esec extract
--help`` (a fresh process each run: interpreter start, imports, click), median of
``--runs`` runs after one warm-up run (which fills the file cache), with the machine's load
average before and after.

Each run is ``python -c "from esec.cli import main; raise SystemExit(main())" ARGS``, what
the ``esec`` console script does. ``--src DIR`` times another checkout's ``src`` folder
with this environment's packages (put first on ``PYTHONPATH``), so that before and after
are measured on the same machine in one sitting::

    git archive OLD_COMMIT src | tar -x -C /tmp/old
    python benchmarks/cli_startup.py --src /tmp/old/src
    python benchmarks/cli_startup.py [--runs 9] [--json]

Prints one line per command (median, min and max in milliseconds) and, per command, the
heavy libraries the process imported (scikit-learn, SciPy, hmmlearn, matplotlib, numpy).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

COMMANDS: tuple[tuple[str, ...], ...] = (("--help",), ("extract", "--help"))
HEAVY: tuple[str, ...] = ("sklearn", "scipy", "hmmlearn", "matplotlib", "numpy")

_ENTRY = "from esec.cli import main; raise SystemExit(main())"
# The entry point as above, then the heavy libraries loaded, on stderr.
_PROBE = """
import sys
from esec.cli import main
main(sys.argv[1:])
print("HEAVY " + " ".join(m for m in {heavy!r} if m in sys.modules), file=sys.stderr)
"""


def _env(src: Path | None) -> dict[str, str]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(src.resolve()), *filter(None, [env.get("PYTHONPATH")])])
    return env


def time_command(args: tuple[str, ...], runs: int, src: Path | None) -> list[float]:
    """Wall times in seconds of ``esec ARGS`` (output discarded), after one warm-up run."""
    env = _env(src)
    times = []
    for k in range(runs + 1):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", _ENTRY, *args], stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, check=True, env=env)
        if k:
            times.append(time.perf_counter() - t0)
    return times


def heavy_imports(args: tuple[str, ...], src: Path | None) -> list[str]:
    """The libraries of :data:`HEAVY` that ``esec ARGS`` imports."""
    out = subprocess.run([sys.executable, "-c", _PROBE.format(heavy=HEAVY), *args],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         check=True, env=_env(src)).stderr
    line = next(x for x in out.splitlines() if x.startswith("HEAVY"))
    return line.split()[1:]


def run(runs: int = 9, src: Path | None = None) -> dict[str, dict[str, Any]]:
    """Per command (``"esec --help"``, ``"esec extract --help"``): median, min and max wall
    time in ms over ``runs`` runs, and the heavy libraries it imports."""
    results: dict[str, dict[str, Any]] = {}
    for cmd in COMMANDS:
        times = time_command(cmd, runs, src)
        results["esec " + " ".join(cmd)] = {
            "median_ms": 1000 * statistics.median(times),
            "min_ms": 1000 * min(times),
            "max_ms": 1000 * max(times),
            "runs": len(times),
            "heavy_imports": heavy_imports(cmd, src),
        }
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--runs", type=int, default=9, help="timed runs per command")
    parser.add_argument("--src", type=Path, default=None,
                        help="the src folder of another checkout (default: the installed esec)")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    args = parser.parse_args()
    if args.runs < 1:
        parser.error("--runs: expected at least 1")
    if args.src is not None and not (args.src / "esec" / "cli").is_dir():
        parser.error(f"--src: {args.src} holds no esec/cli")
    load_before = os.getloadavg()
    results = run(args.runs, args.src)
    load_after = os.getloadavg()
    where = str(args.src) if args.src is not None else "installed esec"
    doc = {"esec": where, "cores": os.cpu_count(),
           "load_average_1_5_15_before": [round(x, 2) for x in load_before],
           "load_average_1_5_15_after": [round(x, 2) for x in load_after],
           "commands": results}
    if args.json:
        print(json.dumps(doc, indent=1))
        return
    print(f"{where}  (load average before {load_before[0]:.2f} {load_before[1]:.2f} "
          f"{load_before[2]:.2f}, after {load_after[0]:.2f} {load_after[1]:.2f} "
          f"{load_after[2]:.2f}; {os.cpu_count()} cores)")
    for name, r in results.items():
        print(f"{name:<22} median {r['median_ms']:7.1f} ms  (min {r['min_ms']:.1f}, max "
              f"{r['max_ms']:.1f}, {r['runs']} runs)  imports: "
              f"{', '.join(r['heavy_imports']) or 'none of ' + '/'.join(HEAVY)}")


if __name__ == "__main__":
    main()
