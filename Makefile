# envelope: `make envelope` computes the envelope of motion, `make test` runs the tests,
# `make docs` writes the API reference into docs/api/.
# Each creates .venv and installs the package the first time (nothing to install by hand).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CONFIG ?= configs/default.toml
DIRECTIONS ?= 400
WORKERS ?= 2

.PHONY: envelope test test-fast test-slow docs bench bench-accuracy validation configs clean \
	bytecode

# The install: uv (PyPI's `uv`, bootstrapped by the venv's pip) when it can, about 40 s where pip
# takes 1 min 45 s of one core (README: Dependencies); pip if uv cannot (the same packages).
# Bytecode is compiled at install: imports then read it, also where PYTHONDONTWRITEBYTECODE is set.
EXTRAS := .[test,cluster,docs]

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	{ $(BIN)/pip install --quiet uv \
	  && $(BIN)/uv pip install --quiet --python $(BIN)/python --compile-bytecode -e '$(EXTRAS)'; } \
	|| { echo "uv could not install; installing with pip"; \
	     $(BIN)/pip install --quiet --upgrade pip && $(BIN)/pip install --quiet -e '$(EXTRAS)'; }
	touch $(STAMP)

# The package's own bytecode, brought up to date before every command below (the install
# compiles the dependencies'; the sources of an editable install are not): where
# PYTHONDONTWRITEBYTECODE is set, as in many containers, every process would compile them
# again, about 0.1 s of each command's start.
bytecode: $(STAMP)
	$(BIN)/python -m compileall -q envelope

# its last line names the STL of the envelope (results/<config name>/envelope.stl)
envelope: bytecode
	$(BIN)/envelope run --config $(CONFIG) --directions $(DIRECTIONS) --workers $(WORKERS)

# `make test`: the whole suite (what CI runs, .ci/run); `make test-fast` leaves out the tests
# marked slow (the interruption of real runs, the border and mobile-hyoid runs through the CLI:
# about a minute and a half) while developing.
# On two processes (pytest-xdist); loadgroup keeps the tests that share a module's fixture on
# one worker and, with the collection order kept, runs the slow groups first (tests/conftest.py).
PYTEST_XDIST := -n 2 --dist loadgroup --no-loadscope-reorder

test: bytecode
	$(BIN)/pytest -q $(PYTEST_XDIST)

test-fast: bytecode
	$(BIN)/pytest -q $(PYTEST_XDIST) -m "not slow"

test-slow: bytecode
	$(BIN)/pytest -q $(PYTEST_XDIST) -m slow

# The API reference (pdoc, the docs extra) from the docstrings of the envelope package.
docs: $(STAMP)
	$(BIN)/pdoc envelope '!envelope\..*' -o docs/api

bench: bytecode
	$(BIN)/python benchmarks/bench.py

# The envelope at integration steps of 0.05 (reference) to 0.5 ms (docs/validation.md).
bench-accuracy: bytecode
	$(BIN)/python benchmarks/step_accuracy.py

# The border movements of every config and what each recruits (docs/validation.md).
validation: bytecode
	$(BIN)/python benchmarks/validation.py

# Regenerate configs/*.toml from the published data (developers only; needs ../shared/data).
configs: $(STAMP)
	$(BIN)/python tools/build_configs.py ../shared/data

# numba caches the compiled kernels beside the sources; a cached function does not notice edits
# in another module it calls, so developers editing jitted code clear them
clean:
	rm -rf $(VENV) results/*/ .pytest_cache
	find envelope -name '*.nbi' -o -name '*.nbc' | xargs rm -f
