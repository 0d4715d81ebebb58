# Every target creates .venv and installs what it needs when missing.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo study test browser lint bench fuzz clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PY) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
	$(BIN)/python -m pip install -q -e '.[dev]'
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/esec demo

# The human prediction study (thesis ch. 5) in the browser, on simulated scenes: open the
# printed address; /researcher shows progress. Scenes and database stay in $(STUDY_DIR).
STUDY_DIR ?= study-run
STUDY_PER_CLASS ?= 3
STUDY_PORT ?= 8000
study: $(STAMP)
	@test -d $(STUDY_DIR)/scenes || $(BIN)/esec simulate --out $(STUDY_DIR)/scenes \
		--per-class $(STUDY_PER_CLASS) --seed 5
	$(BIN)/esec study serve --scenes $(STUDY_DIR)/scenes --db $(STUDY_DIR)/study.sqlite \
		--port $(STUDY_PORT)

# The browser tests drive Debian's Chromium (Playwright's own download is not reachable).
CHROMIUM := $(shell command -v chromium 2>/dev/null)
browser:
ifeq ($(CHROMIUM),)
	DEBIAN_FRONTEND=noninteractive apt-get update -q
	DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium
endif

test: $(STAMP) browser
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy
	$(BIN)/python -m pytest -n 2 -m "not slow"
	$(BIN)/python -m pytest -m slow; rc=$$?; [ $$rc -eq 0 ] || [ $$rc -eq 5 ]

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

# The readers' fuzz suite at length (`make test` runs it briefly): FUZZ_EXAMPLES cases per
# fuzz test, then the figures (cases, exits, tracebacks, timeouts, memory errors, warnings).
FUZZ_EXAMPLES ?= 100
fuzz: $(STAMP)
	rm -f .fuzz-tally.jsonl
	ESEC_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) ESEC_FUZZ_TALLY=$(CURDIR)/.fuzz-tally.jsonl \
	  $(BIN)/python -m pytest -n 2 -q tests/test_fuzz_recording.py \
	  tests/test_fuzz_takes.py; rc=$$?; \
	  $(BIN)/python tests/fuzz_harness.py --summary .fuzz-tally.jsonl; exit $$rc

clean:
	rm -rf $(VENV) build study-run src/*.egg-info .pytest_cache .mypy_cache .hypothesis \
	  .fuzz-tally.jsonl
