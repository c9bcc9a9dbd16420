# humo: `make demo` runs the main job on embedded defaults, `make test` runs the whole suite.
# Both create .venv and install the project into it first (idempotent).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
OUT    := out/demo
JOBS   ?= 2

.PHONY: install test demo bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev,demo]'
	@command -v npm >/dev/null 2>&1 && npm install --silent --prefix .cache/node gltf-validator >/dev/null 2>&1 || echo "note: no npm: the glTF validator test will skip"
	@touch $(STAMP)

test: install
	$(BIN)/python -m pytest -q -n $(JOBS) tests

demo: install
	@mkdir -p $(OUT)
	$(BIN)/humo model info

bench: install
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf out .pytest_cache .hypothesis
