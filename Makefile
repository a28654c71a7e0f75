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

# Two workers (the machine's two cores), a test file to a worker (its app server and browser shared by its tests);
# then the browser tests on their own: they type at a person's pace, and a page or server starved of CPU by the
# other worker's numerics stalls for seconds (a stall longer than the pause in typing applies an in-between value).
pytest: install
	$(BIN)/pytest -n 2 --dist loadfile -m "not slow and not browser"
	@# Without Chromium or Playwright (and CI unset) the browser modules skip and pytest collects nothing (its status 5): not a failure.
	$(BIN)/pytest -m "browser and not slow"; status=$$?; \
	if [ $$status -eq 5 ] && [ -z "$$CI" ]; then echo "browser tests skipped: no Chromium (apt-get install -y chromium) or no Playwright"; \
	else exit $$status; fi

test: lint typecheck pytest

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
