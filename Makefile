# The whole set-up: `make test` and `make demo` create .venv, install the project into it
# (editable, with the test extras) and run. `make test` also installs Debian's chromium for
# the browser test when it is missing and apt-get can (as root).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test demo bench bench-placo browser clean docs docs-figures

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing chromium for the browser test"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else echo "chromium missing and not root: the browser test will be skipped"; fi; }

# one pytest worker per core (pytest-xdist): most tests wait on subprocesses, Chromium or the
# compiler, so two workers on two cores take about half the time of one
test: $(STAMP) browser
	$(BIN)/python -m pytest -n auto

demo: $(STAMP)
	$(BIN)/toolkit check phantom --samples 300
	$(BIN)/toolkit check rrpr --samples 300
	$(BIN)/toolkit singularities phantom
	$(BIN)/toolkit report problems -o report
	@echo "open file://$(CURDIR)/report/index.html in a browser (report/index.md is the same in Markdown)"

# the documentation site, warnings as errors (a broken reference or a missing page fails it); its
# file-format tables, JSON Schemas, problem-kind tables and figures are made by the build
# (docs/_generated/), the pages' code is run by tests/test_docs.py
docs: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	$(BIN)/python -m sphinx -W --keep-going -b html docs docs/_build/html
	@echo "open file://$(CURDIR)/docs/_build/html/index.html in a browser"

# the README's one picture (the site's figures are drawn by `make docs`, not committed)
docs-figures: demo
	cp report/figures/phantom_singular_set.png docs/phantom_sigma_min.png

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	cd benchmarks && ../$(BIN)/python run_all.py

bench-placo: $(STAMP)
	test -x benchmarks/.venv-placo/bin/python || $(PYTHON) -m venv benchmarks/.venv-placo
	benchmarks/.venv-placo/bin/python -m pip install --quiet "pin==3.8.*" placo==0.10.2
	$(MAKE) bench

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis report benchmarks/results docs/_build docs/_generated
