# Quick start: `make run` (default case C47, coarse) and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: run test install validate clean check mutants gpu-compile

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# stamps: the package alone for `run`, with the test extras for `test`
$(VENV)/.run-deps: $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e .
	touch $@

$(VENV)/.test-deps: $(VENV)/.run-deps
	$(BIN)/pip install --quiet -e ".[test]"
	touch $@

install: $(VENV)/.run-deps

run: $(VENV)/.run-deps
	$(BIN)/sloshsph run --overwrite

# two pytest workers (pytest-xdist), each module on one worker so that a module's shared
# fixture (a long run) is computed once; TEST_WORKERS=0 runs in this process alone
TEST_WORKERS ?= 2
test: $(VENV)/.test-deps
	$(BIN)/python -m pytest -q $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadscope)

# the validation and conservation tiers against variants measured as worse (tests/mutants.py):
# per variant the first failing test, or NOT CAUGHT; a tier run per variant (scripts/mutants.py)
mutants: $(VENV)/.test-deps
	$(BIN)/python scripts/mutants.py

validate: $(VENV)/.test-deps
	$(BIN)/python validation/study.py

# the fast tiers: unit and conservation tests (1 min 44 s of CPU time; 6 min wall
# measured on 2 cores shared at load 9-12, dominated by the conservation runs)
check: $(VENV)/.test-deps
	$(BIN)/python -m pytest -q tests/unit tests/conservation

# every CUDA kernel compiled to PTX by numba-cuda's real compiler, no GPU needed
# (scripts/gpu_compile.py), in a venv of its own: numba-cuda replaces numba's CUDA target
# and brings NVVM (about 1.2 GB)
$(VENV)-gpu/.deps: pyproject.toml
	$(PYTHON) -m venv $(VENV)-gpu
	$(VENV)-gpu/bin/pip install --quiet --upgrade pip
	$(VENV)-gpu/bin/pip install --quiet -e ".[gpu]" "numba-cuda[cu12]"
	touch $@

gpu-compile: $(VENV)-gpu/.deps
	$(VENV)-gpu/bin/python scripts/gpu_compile.py

# the environment and build products only; results (runs/, sweeps/) are never deleted
clean:
	rm -rf $(VENV) $(VENV)-gpu build src/*.egg-info site

# the documentation site into site/ (MkDocs, strict; opens offline from site/index.html);
# docs-check also screenshots it with headless Chromium (docs/screenshots/)
.PHONY: docs docs-check
$(VENV)/.docs-deps: $(VENV)/.run-deps
	$(BIN)/pip install --quiet -e ".[docs]"
	touch $@

docs: $(VENV)/.docs-deps
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

docs-check: $(VENV)/.docs-deps
	$(BIN)/python scripts/docs_check.py
