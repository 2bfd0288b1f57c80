# vlmm: the two commands are `make figures` and `make test`; each builds .venv
# first when it is missing or older than requirements.txt / pyproject.toml.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg
export VTK_DEFAULT_OPENGL_WINDOW := vtkEGLRenderWindow
# Every notebook and test sees the same thread count, so timings in `make bench`
# are comparable and BLAS reductions are done the same way every run.
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1

LIB := $(wildcard vlmm/*.py vlmm/*/*.py)
SYNTH := $(wildcard vlmm/synthetic/*.py) vlmm/tracking.py vlmm/datasets.py
NOTEBOOKS := $(sort $(wildcard notebooks/[0-9][0-9]-*.ipynb))
# The data files `datasets.load` reads; `make data` writes them all at once.
DATA := synthetic_data/manifest.json
EXECUTE := TQDM_DISABLE=1 $(BIN)/jupyter nbconvert --to notebook --execute --inplace \
	--ExecutePreprocessor.timeout=600 \
	--ExecutePreprocessor.record_timing=False \
	--ExecutePreprocessor.store_widget_state=False
NBVAL := TQDM_DISABLE=1 $(BIN)/python -m pytest --nbval --nbval-current-env \
	--nbval-sanitize-with notebooks/sanitize.cfg

.PHONY: all figures data test unit nbval bench readme lab scrub clean venv
all: figures

venv: $(STAMP)
$(STAMP): requirements.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $@

# ---- data -------------------------------------------------------------------
data: $(DATA)
$(DATA): $(SYNTH) | $(STAMP)
	$(BIN)/python -m vlmm.datasets --regenerate
	touch $@

# ---- figures: one rule per notebook, its figures as a grouped target ----------
# A notebook's figures depend on the notebook, the data and the library; the
# recipe executes the notebook top to bottom in place, then touches its figures
# so they are newer than the rewritten notebook and a second run does nothing.
define notebook_rule
$(2) &: $(1) $(DATA) $(LIB) $(3) | $(STAMP)
	$(EXECUTE) $(1)
	touch $(2)
endef

FIG00 := figures/fig00_states_vs_memory.png figures/fig00_pfsa.png
$(eval $(call notebook_rule,notebooks/00-vlmm-primer.ipynb,$(FIG00),))

FIG01 := figures/fig01a_shape_representation.png figures/fig01b_routine_2d.png \
	figures/fig02_routine_3d.png
$(eval $(call notebook_rule,notebooks/01-synthetic-data.ipynb,$(FIG01),))

FIG02 := figures/fig03_memory_histograms.png figures/fig03_states.csv \
	figures/synthesis_prototype_vlmm.png
$(eval $(call notebook_rule,notebooks/02-prototype-vlmm.ipynb,$(FIG02),))

FIG03 := figures/fig04_prediction_error.png figures/fig04_prediction_error.csv \
	figures/fig07_extrapolation.png
$(eval $(call notebook_rule,notebooks/03-prototype-prediction.ipynb,$(FIG03),))

FIG04 := figures/fig05_hierarchical_model.png figures/fig05_structure.csv \
	figures/fig08_memory_histograms_structured.png figures/fig08_states.csv
$(eval $(call notebook_rule,notebooks/04-structured-model.ipynb,$(FIG04),))

FIG05 := figures/fig09_synthesis_strips.png figures/fig09_order.csv \
	figures/fig06_synthesized_humanoid.png figures/fig06_synthesized_humanoid.gif
$(eval $(call notebook_rule,notebooks/05-structured-synthesis.ipynb,$(FIG05),))

FIG06 := figures/fig10_prediction_error_structured.png figures/fig10_prediction_error.csv \
	figures/fig07b_extrapolation_structured.png
$(eval $(call notebook_rule,notebooks/06-structured-prediction.ipynb,$(FIG06),))

# The table reads the CSVs notebooks 02-06 write.
FIG07 := figures/table_paper_vs_replication.csv figures/table_paper_vs_replication.md
$(eval $(call notebook_rule,notebooks/07-paper-vs-replication.ipynb,$(FIG07),\
	figures/fig03_states.csv figures/fig04_prediction_error.csv figures/fig05_structure.csv \
	figures/fig08_states.csv figures/fig09_order.csv figures/fig10_prediction_error.csv))

FIG08 := figures/fig11_selection_epsilon.png
$(eval $(call notebook_rule,notebooks/08-model-selection.ipynb,$(FIG08),))

FIGURES := $(FIG00) $(FIG01) $(FIG02) $(FIG03) $(FIG04) $(FIG05) $(FIG06) $(FIG07) $(FIG08)
figures: $(FIGURES)

# ---- tests --------------------------------------------------------------------
# Unit and property tests, then strict nbval over every notebook. nbval writes
# the figures it regenerates to .tmp/figures (never over the committed ones);
# the last step compares them with the committed figures and CSVs.
REGEN := $(CURDIR)/.tmp/figures
test: $(STAMP)
	$(BIN)/python -m pytest tests vlmm --doctest-modules
	rm -rf $(REGEN) && mkdir -p $(REGEN)
	VLMM_FIGURES=$(REGEN) $(NBVAL) $(NOTEBOOKS)
	VLMM_REGENERATED=$(REGEN) $(BIN)/python -m pytest tests/test_reproducible.py -k regenerated

unit: $(STAMP)
	$(BIN)/python -m pytest tests vlmm --doctest-modules

nbval: $(STAMP)
	mkdir -p $(REGEN)
	VLMM_FIGURES=$(REGEN) $(NBVAL) $(NOTEBOOKS)

bench: $(STAMP)
	$(BIN)/python bench/bench_vlmm.py
	$(BIN)/python bench/bench_behaviour.py

# Copy the generated tables (paper vs replication, benchmark, timings) into
# README.md between their markers; a test checks they stay in sync.
readme: $(STAMP)
	$(BIN)/python -m vlmm._readme

lab: $(STAMP)
	$(BIN)/jupyter lab notebooks

# Strip noise from notebooks but keep outputs and counts (pyro's `make scrub`).
scrub: $(STAMP)
	$(BIN)/nbstripout --keep-output --keep-count $(NOTEBOOKS)

# Caches only: committed figures, data and notebooks are never removed.
clean:
	rm -rf .tmp .pytest_cache .hypothesis build dist *.egg-info
	find . -path ./.venv -prune -o \( -name __pycache__ -o -name .ipynb_checkpoints \) -type d -print0 \
		| xargs -0 rm -rf
