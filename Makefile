# softridge: two commands do everything on a fresh machine with only Python.
#   make sweep   create .venv, install, run the default scene, write runs/<name>.h5 and its plots
#   make test    create .venv if needed, install, run the whole test suite
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCENE  ?= configs/seed-asymmetric-working-nonlinear.toml
RUN    := runs/$(basename $(notdir $(SCENE))).h5

.PHONY: all sweep seed converge test smoke bench stress brute fit fit-shuttleworth venv clean

all: test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

sweep: $(STAMP)
	$(BIN)/softridge sweep $(SCENE) -o $(RUN) --overwrite
	$(BIN)/softridge plot $(RUN)

# the seed paper's nonlinear scenes over 1e-4 ... 1e3 v* and their overview figure (several minutes)
SEED := linear-check large-deformation symmetric-shuttleworth asymmetric-working asymmetric-printed
seed: $(STAMP)
	for s in $(SEED); do $(BIN)/softridge sweep configs/seed-$$s-nonlinear.toml -o runs/seed/$$s.h5 || true; done
	$(BIN)/softridge plot $(foreach s,$(SEED),runs/seed/$(s).h5) -o runs/seed/figures

# error against run time of the seed scenes that have a solution, at v* and 100 v* (a few minutes)
SOLVED := linear-check large-deformation symmetric-shuttleworth asymmetric-working
converge: $(STAMP)
	for s in $(SOLVED); do $(BIN)/softridge converge configs/seed-$$s-nonlinear.toml --speeds 1,100 -o runs/converge/$$s.h5 || true; done
	$(BIN)/softridge plot $(foreach s,$(SOLVED),runs/converge/$(s).h5) -o runs/converge/figures

test: $(STAMP)
	$(BIN)/python -m pytest -q

smoke: $(STAMP)
	$(BIN)/python -m pytest -q -m smoke

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_linear.py
	$(BIN)/python benchmarks/bench_nonlinear.py
	$(BIN)/python benchmarks/bench_parallel.py
	$(BIN)/python benchmarks/bench_graded.py
	$(BIN)/python benchmarks/bench_scenes.py
	$(BIN)/python benchmarks/bench_layers.py
	$(BIN)/python benchmarks/bench_fit.py

# every stiff and extreme scene of configs/stress/ in full, then their table, then the
# graded mesh's order test against meshes four times finer, then the periodic grid's estimates against
# the graded mesh, then the graded mesh's estimates on layers against finer levels and a Shuttleworth effect on layers against the periodic grid, then the long tests (marked stress: the linear and nonlinear fits' coverage over
# noise draws, a layer's periodic comparison at h0 = 1, a Shuttleworth layer against the periodic grid, the symmetric Shuttleworth convergence study, the periodic grid's unresolved crossover at n = 0.7) (about two and a half hours: the joint fits' coverage alone took an hour on a shared host)
STRESS := $(basename $(notdir $(wildcard configs/stress/*.toml)))
stress: $(STAMP)
	mkdir -p runs/stress
	for s in $(filter-out n-1.0,$(STRESS)); do $(BIN)/softridge sweep configs/stress/$$s.toml -o runs/stress/$$s.h5 --overwrite -q || true; done
	$(BIN)/softridge sweep configs/stress/n-1.0.toml -o runs/stress/n-1.0.h5 || true
	$(BIN)/python benchmarks/stress_table.py $(foreach s,$(filter-out n-1.0,$(STRESS)),runs/stress/$(s).h5)
	$(BIN)/python benchmarks/graded_order.py
	$(BIN)/python benchmarks/periodic_against_graded.py
	$(BIN)/python benchmarks/layers_graded_honesty.py
	$(BIN)/python benchmarks/layers_shuttleworth_graded.py
	$(BIN)/python -m pytest -q -s -m stress

# the example fit: synthetic angles of water on PDMS (linear theory, Upsilon_s = 27 mN/m, 0.3 deg noise)
# fitted back for Upsilon_s and theta_eq, with its figure
fit: $(STAMP)
	$(BIN)/softridge fit configs/pdms-water.toml configs/data/pdms-water-synthetic.csv --free linear.upsilon --free linear.theta_eq -o runs/pdms-water-fit.json
	$(BIN)/softridge plot runs/pdms-water-fit.json

# the joint fit: synthetic theta and theta_S (0.3 and 0.5 deg noise) of water on PDMS with a Shuttleworth
# effect on both surfaces (nonlinear solver, gamma_SL^1 = 4.4 mN/m, gamma_SL^2 = 0.3 N/m), fitted back for
# both from 0 and 0.2 N/m, with its figure (about half a minute)
fit-shuttleworth: $(STAMP)
	$(BIN)/softridge fit configs/pdms-water-shuttleworth.toml configs/data/pdms-water-shuttleworth-synthetic.csv --free 'surface.SL[1]' --free 'surface.SL[2]' --set 'surface.SL=[0.0536, 0.0, 0.2]' -o runs/pdms-water-shuttleworth-fit.json
	$(BIN)/softridge plot runs/pdms-water-shuttleworth-fit.json

# the isolated line at Upsilon = gamma by brute force (raw periodic solves, no tail or far-field model)
# beside the graded mesh's value and estimate (a few minutes a speed)
brute: $(STAMP)
	$(BIN)/python benchmarks/brute_force.py 1,10

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
