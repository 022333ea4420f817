# Two commands on a fresh clone: `make demo` and `make test`. Both create .venv and install first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test test-fast lint docs bench bench-quick clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[rl,ps,dev,docs]'
	touch $(STAMP)

demo: install
	$(BIN)/nogo reproduce --quick --out results

test: install
	$(BIN)/python -m pytest -q

lint: install  # ruff over the source, the tests and the benchmarks (what CI runs)
	$(BIN)/ruff check src tests benchmarks

docs: install  # the documentation site into site/ (CI builds it with --strict)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir site

test-fast: install  # the suite without the tests marked slow (under a minute)
	$(BIN)/python -m pytest -q -m "not slow"

bench: install  # every benchmark at full size (hours), then BENCHMARKS.md from benchmarks/results/
	$(BIN)/python -m benchmarks.run

bench-quick: install  # every benchmark at its small size (minutes), then BENCHMARKS.md
	$(BIN)/python -m benchmarks.run --quick

clean:
	rm -rf $(VENV) results .pytest_cache
