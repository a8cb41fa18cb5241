# ospace: `make reproduce` runs the main job, `make test` runs every test.
# Both create .venv when it is missing and install environment.txt into it first.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.ospace-installed

# The shared read-only datasets beside the checkout, when they are there; a user without
# them sets OSPACE_DATA or runs `python -m ospace_lib fetch NAME`.
ifneq ($(wildcard ../shared/datasets),)
export OSPACE_DATA ?= $(abspath ../shared/datasets)
endif
# Same results on every machine: no hash randomisation, a fixed thread count, headless plots.
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg
export OMP_NUM_THREADS ?= 2

.PHONY: env reproduce test test-lib test-notebooks lab bench clean

env: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade-strategy only-if-needed -r environment.txt
	grep '^#no-deps ' environment.txt | sed 's/^#no-deps //' | xargs -r $(PY) -m pip install --no-deps
	$(PY) -m pip install --no-deps --no-build-isolation -e .
	$(PY) -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (ospace)" >/dev/null
	# build matplotlib's font cache now: its one-time message on stderr would fail strict nbval
	$(PY) -c "import matplotlib.pyplot" 2>/dev/null
	touch $(STAMP)

reproduce: $(STAMP)
	$(PY) -m ospace_lib reproduce --out reports/

test: test-lib test-notebooks

test-lib: $(STAMP)
	$(PY) -m pytest tests/

test-notebooks: $(STAMP)
	$(PY) -m pytest --nbval --nbval-current-env notebooks/

lab: $(STAMP)
	$(VENV)/bin/jupyter lab notebooks/

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info
