"""Run ``esec`` command lines on fuzzed input in a sandbox process and judge the outcome.

The sandbox is one long-lived child Python process (imports paid once) with an address
space limit; each case runs :func:`esec.cli.main` in-process there with a wall-clock
alarm, stdout/stderr captured and every warning recorded. A case is ``ok`` when it ends
in exit 0, or in exit 2 with exactly one error line (besides ``esec: warning:`` lines) and
no traceback, within the time
and memory bounds and without a numpy RuntimeWarning. Anything else is a finding:
``traceback``, ``timeout``, ``memory``, ``warning``, ``bad-exit``, ``bad-output`` or
``crash`` (the child died).

With ``ESEC_FUZZ_TALLY=FILE`` every case appends its outcome to FILE (one JSON line);
``python tests/fuzz_harness.py --summary FILE`` prints the figures.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import select
import signal
import subprocess
import sys
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path
from typing import Any

#: Wall-clock bound of one case (seconds) and address space the sandbox may add (bytes).
CASE_SECONDS = float(os.environ.get("ESEC_FUZZ_SECONDS", "60"))
MEMORY_BYTES = int(float(os.environ.get("ESEC_FUZZ_MEMORY", str(3 * 2**30))))
OUTCOMES = ("ok", "traceback", "timeout", "memory", "warning", "bad-exit", "bad-output",
            "crash")


class _Timeout(BaseException):
    """Raised by the alarm inside a case (BaseException: no ``except Exception`` eats it)."""


def _alarm(signum: int, frame: Any) -> None:
    raise _Timeout


def _error_lines(stderr: str) -> list[str]:
    """The lines of stderr that are not plausibility warnings (``esec: warning: ...``,
    which a command may print before it fails)."""
    return [ln for ln in stderr.splitlines() if not ln.startswith("esec: warning: ")]


def run_case(argv: list[str], seconds: float) -> dict[str, Any]:
    """Run one command line in this process and judge it (the sandbox's side)."""
    from esec.cli import main

    out, err = io.StringIO(), io.StringIO()
    code: int | None = None
    outcome, detail = "ok", ""
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(argv)
                except SystemExit as exc:  # argparse
                    code = exc.code if isinstance(exc.code, int) else 2
        except _Timeout:
            outcome, detail = "timeout", f"over {seconds:g} s"
        except MemoryError:
            outcome, detail = "memory", "MemoryError"
        except BaseException:
            outcome, detail = "traceback", traceback.format_exc()[-2000:]
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    numpy_warnings = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    stderr = err.getvalue()
    if outcome == "ok":
        if numpy_warnings:
            outcome, detail = "warning", numpy_warnings[0]
        elif code not in (0, 2):
            outcome, detail = "bad-exit", f"exit {code}: {stderr[-500:]}"
        elif "Traceback" in stderr or (code == 2 and len(_error_lines(stderr)) != 1):
            outcome, detail = "bad-output", stderr[-1000:]
    return {"argv": argv, "code": code, "outcome": outcome, "detail": detail,
            "stderr": stderr[-1000:], "seconds": round(time.perf_counter() - start, 3)}


def serve() -> None:
    """The sandbox: one case per JSON line on stdin, one result per line on stdout."""
    import esec.cli  # noqa: F401  (imports before the memory limit: they are not the case)

    with open("/proc/self/statm") as fh:
        used = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    limit = used + MEMORY_BYTES
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    reply = sys.stdout
    sys.stdout = sys.stderr  # nothing but results on the pipe
    for line in sys.stdin:
        case = json.loads(line)
        result = run_case(case["argv"], case["seconds"])
        reply.write(json.dumps(result) + "\n")
        reply.flush()


class Sandbox:
    """The parent's handle on the sandbox process (restarted when it dies)."""

    def __init__(self) -> None:
        self._proc: subprocess.Popen[str] | None = None

    def _start(self) -> subprocess.Popen[str]:
        env = {k: v for k, v in os.environ.items() if k != "ESEC_LIMITS"}
        env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MPLBACKEND="Agg")
        return subprocess.Popen(
            [sys.executable, __file__, "--serve"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env,
        )

    def run(self, argv: list[str], seconds: float = CASE_SECONDS) -> dict[str, Any]:
        if self._proc is None or self._proc.poll() is not None:
            self._proc = self._start()
        proc = self._proc
        assert proc.stdin is not None and proc.stdout is not None
        proc.stdin.write(json.dumps({"argv": argv, "seconds": seconds}) + "\n")
        proc.stdin.flush()
        # Imports on the first case and a stuck C loop the alarm cannot stop: extra slack.
        ready, _, _ = select.select([proc.stdout], [], [], seconds + 120)
        line = proc.stdout.readline() if ready else ""
        if not line:
            proc.kill()
            proc.wait()
            self._proc = None
            what = "timeout" if not ready else "crash"
            result = {"argv": argv, "code": None, "outcome": what,
                      "detail": f"sandbox {'hung' if not ready else 'died'}", "stderr": "",
                      "seconds": None}
        else:
            result = json.loads(line)
        _tally(result)
        return result

    def close(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            assert self._proc.stdin is not None
            self._proc.stdin.close()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        self._proc = None


def _tally(result: dict[str, Any]) -> None:
    path = os.environ.get("ESEC_FUZZ_TALLY")
    if not path:
        return
    entry = {"outcome": result["outcome"], "code": result["code"],
             "seconds": result["seconds"], "command": result["argv"][0],
             "detail": result["detail"][:300], "stderr": result["stderr"][:200]}
    with open(path, "a", encoding="utf-8") as fh:  # one short line per write: atomic append
        fh.write(json.dumps(entry) + "\n")


def summary(path: Path) -> str:
    """The figures of a tally file."""
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    by = Counter(r["outcome"] for r in rows)
    codes = Counter(r["code"] for r in rows if r["outcome"] == "ok")
    commands = Counter(r["command"] for r in rows)
    slowest = max((r["seconds"] or 0.0 for r in rows), default=0.0)
    lines = [
        f"fuzz: {len(rows)} cases run "
        f"({', '.join(f'{k} {v}' for k, v in sorted(commands.items()))})",
        f"fuzz: {codes.get(0, 0)} exit 0, {codes.get(2, 0)} exit 2 with one error line",
        f"fuzz: {by.get('traceback', 0)} tracebacks, {by.get('timeout', 0)} timeouts "
        f"(bound {CASE_SECONDS:g} s), {by.get('memory', 0)} memory errors (bound "
        f"{MEMORY_BYTES / 2**30:g} GiB), {by.get('warning', 0)} numpy warnings, "
        f"{by.get('bad-exit', 0) + by.get('bad-output', 0)} bad exits or outputs, "
        f"{by.get('crash', 0)} crashes",
        f"fuzz: slowest case {slowest:.2f} s",
    ]
    for r in rows:
        if r["outcome"] != "ok":
            lines.append(f"finding: {r['outcome']}: {r['detail'][:200]!r}")
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--serve"]:
        serve()
    elif sys.argv[1:2] == ["--summary"]:
        print(summary(Path(sys.argv[2])))
    else:
        raise SystemExit("usage: fuzz_harness.py --serve | --summary TALLY")
