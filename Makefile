# humo: `make demo` runs the main job on embedded defaults, `make test` runs the whole suite.
# Both create .venv and install the project into it first (idempotent).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
OUT    := out/demo
JOBS   ?= 2

.PHONY: install test demo bench bench-ompl clean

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
	$(BIN)/humo scene check scenes/picking.yaml
	$(BIN)/humo mocap index deepmimic -o $(OUT)/mocap-db.npz
	$(BIN)/humo mocap info $(OUT)/mocap-db.npz
	$(BIN)/humo plan scenes/picking.yaml -o $(OUT)/hmp.npz
	$(BIN)/humo map $(OUT)/hmp.npz --mocap $(OUT)/mocap-db.npz -o $(OUT)/map.npz
	$(BIN)/humo criteria $(OUT)/map.npz -o $(OUT)/criteria-hmp.npz
	$(BIN)/humo blend $(OUT)/hmp.npz --mocap $(OUT)/mocap-db.npz --map $(OUT)/map.npz --criteria $(OUT)/criteria-hmp.npz -o $(OUT)/hmt1.npz
	$(BIN)/humo criteria $(OUT)/hmt1.npz -o $(OUT)/criteria-hmt1.npz
	$(BIN)/humo plot $(OUT)/criteria-hmp.npz --compare $(OUT)/criteria-hmt1.npz -o $(OUT)/fig7.png
	$(BIN)/humo render $(OUT)/hmt1.npz --color-by rule -o $(OUT)/hmt1-rules.png
	$(BIN)/humo export $(OUT)/hmp.npz -o $(OUT)/hmp.glb
	$(BIN)/humo export $(OUT)/hmp.npz -o $(OUT)/hmp.bvh
	$(BIN)/humo render $(OUT)/hmp.npz -o $(OUT)/sheet.png
	$(BIN)/humo render $(OUT)/hmp.npz -o $(OUT)/anim.gif

bench-ompl: install
	$(BIN)/python benchmarks/bench_ompl.py --seeds 5 --time-limit 60 --jobs $(JOBS)

bench: install
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf out .pytest_cache .hypothesis
