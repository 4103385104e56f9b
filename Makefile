# The whole set-up: `make test` and `make demo` create .venv, install the project into it
# (editable, with the test extras) and run.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test demo bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest

demo: $(STAMP)
	$(BIN)/toolkit check phantom
	$(BIN)/toolkit check rrpr
	$(BIN)/python -c "import toolkit; r = toolkit.load_robot('phantom'); print(r.jacobian([0, 0, 0]))"

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	cd benchmarks && ../$(BIN)/python run_all.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis report
