# Hop Designer: `make app` serves the web app, `make test` runs every check (lint, format, types, tests).
# Both create the virtual environment .venv on first use (Python ≥ 3.11 as python3).

VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: install app test lint typecheck pytest bench mutate screenshots clean

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

app: install
	$(BIN)/hop-designer

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: install
	$(BIN)/mypy

NUMERIC_TESTS := $(BIN)/pytest -n 2 --dist loadfile -m "not slow and not browser"
BROWSER_TESTS := $(BIN)/pytest -m "browser and not slow"

# The browser tests run beside the others, those at the lowest CPU priority (nice 19): the browser tests type at a
# person's pace, and a page or server starved of CPU by the numerics stalls for seconds (a stall longer than the pause
# in typing applies an in-between value); niced, the numerics get only the CPU the browser side leaves. The numeric
# tests run in two workers (the machine's two cores), a test file to a worker (its app server shared by its tests).
# $(1): what runs niced before the numeric tests (e.g. mypy). The browser tests' report follows the others' (on Ctrl-C
# too: a background job ignores SIGINT, so the trap stops it).
# Without Chromium or Playwright (and CI unset) the browser modules skip and pytest collects nothing (its status 5):
# not a failure.
define beside_the_browser_tests
	@log=$$(mktemp); $(BROWSER_TESTS) >$$log 2>&1 & browser=$$!; \
	trap 'kill $$browser 2>/dev/null; wait $$browser; cat $$log; rm -f $$log; exit 130' INT TERM; \
	nice -n 19 sh -c '$(1) $(NUMERIC_TESTS)'; numeric=$$?; \
	wait $$browser; status=$$?; echo "== the browser tests (pytest -m browser)"; cat $$log; rm -f $$log; \
	if [ $$status -eq 5 ] && [ -z "$$CI" ]; then \
	  echo "browser tests skipped: no Chromium (apt-get install -y chromium) or no Playwright"; status=0; fi; \
	[ $$numeric -eq 0 ] && [ $$status -eq 0 ]
endef

pytest: install
	$(call beside_the_browser_tests,)

# mypy runs niced before the numeric tests, beside the browser tests.
test: lint install
	$(call beside_the_browser_tests,$(BIN)/mypy &&)

# Mutation testing of the modules listed under [tool.mutmut] in pyproject.toml (slow: minutes per module on 2
# cores); the score and the survivors are in the README's "Testing" section. `mutmut show NAME` shows a mutant.
mutate: install
	$(BIN)/mutmut run --max-children 2
	$(BIN)/mutmut results

bench: install
	for script in bench/bench_*.py; do echo "== $$script"; $(BIN)/python $$script || exit 1; done

# The README's pictures of the web app (static/app.png, static/status_infeasible.png); tests never write there.
screenshots: install
	$(BIN)/python -m app._screenshots --out static

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis mutants
