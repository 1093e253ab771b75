# Set-up is part of every target: the first run creates .venv and installs the
# project into it, so `make report` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: report test check bench docs clean

# pip shows its progress (1-2 min the first time); PYTHONWARNINGS hides setuptools' notice box about editable
# installs ("Please be careful with folders ... with the same name as your package"), which asks nothing of
# the user: this clone's glidecore/ is the package the editable install points at.
$(STAMP): pyproject.toml
	@echo "make: creating $(VENV) and installing glide with its test extra into it (once; 1-2 min)"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(BIN)/pip install -e '.[test]'
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/glide report --out reports

# everything (what .ci/run calls), on every core: each test file in one worker, the tests of the built
# reports and of the scenario library's runs in one worker each (tests/conftest.py), so each is built once
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadgroup $(PYTEST_ARGS)

# the quick loop while working: everything but the slow and wheel tests, in one process per core (pytest-xdist)
check: $(STAMP)
	$(BIN)/python -m pytest -q -n auto -m "not slow and not wheel" $(PYTEST_ARGS)

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run

# the documentation site into docs/_build/html (user guide, API reference, gallery), warnings as errors
docs: $(STAMP)
	$(BIN)/python docs/build.py

clean:
	rm -rf $(VENV) reports/*.html reports/*.json docs/_build docs/auto_gallery docs/generated
