# One command each. Every target first builds .venv from environment.txt (again when
# environment.txt or pyproject.toml is newer than the last install).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export MPLBACKEND := Agg
export PYTHONHASHSEED := 0
export PIP_DISABLE_PIP_VERSION_CHECK := 1

.PHONY: all figures test unit lab notebooks bench browser-test site site-test lint assignments grade assignments-test clean

all: figures

$(STAMP): environment.txt pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "Python 3.11 or newer is needed (found " + sys.version.split()[0] + ")")'
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade "pip>=24"
	$(PY) -m pip install --quiet -r environment.txt
	@touch $(STAMP)

## figures: run the notebooks (both cores; NB=notebooks/18.2-....ipynb for one) and write every
## figure their save_figure cells draw into figures/ as SVG and PNG (byte-identical on every run);
## the notebook files themselves are left as they are
NB ?= notebooks/*.ipynb notebooks/assignments/*.ipynb
figures: $(STAMP)
	$(PY) tests/tools/notebooks.py figures $(NB)

## test: unit and property tests, then every notebook under strict nbval (pyproject's addopts), on
## 2 workers. nbval compares text outputs only; conftest.py starts the kernels with a profile that
## skips inline PNGs, and each save_figure cell compares its figure with the committed files.
test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadgroup

## unit: the unit and property tests only (quick)
unit: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadgroup tests

## lab: JupyterLab on notebooks/ (ipywidgets ships its JupyterLab extension prebuilt)
lab: $(STAMP)
	$(VENV)/bin/jupyter lab --notebook-dir=notebooks

## notebooks: re-execute every notebook (or NB=...) in place, top to bottom, fresh kernel,
## normalized metadata; writes their figures too
notebooks: $(STAMP)
	$(PY) tests/tools/notebooks.py execute $(NB)

## bench: benchmarks measured side by side in one run, printed as a markdown table
bench: $(STAMP)
	$(PY) tests/benchmarks/run.py

## browser-test: every notebook in JupyterLab, driven in Debian's headless Chromium (installed
## through apt when missing): no errors, explorers render and react, one screenshot per notebook
CHROMIUM     ?= /usr/bin/chromium
BROWSER_TEST := tests/browser/run_in_browser.py
browser-test: $(STAMP) chromium
	$(PY) $(BROWSER_TEST) --chromium $(CHROMIUM)

.PHONY: chromium
chromium:
	@test -x $(CHROMIUM) || { \
	  command -v apt-get >/dev/null || { echo "$(CHROMIUM) is missing and there is no apt-get to install it"; exit 1; }; \
	  echo "installing Debian's chromium (apt-get install -y chromium)"; \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y chromium \
	    || { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium; }; }

## site: the static HTML edition in build/site (index.html), from the committed notebooks without
## running them; MathJax comes from npm into the site, so every page works offline
site: $(STAMP)
	$(PY) tests/tools/site.py

## site-test: every page of build/site in headless Chromium with all off-machine traffic blocked:
## no failed request, every image loaded, the math typeset
site-test: site chromium
	$(PY) tests/browser/site_test.py --chromium $(CHROMIUM)

## lint: ruff (pycodestyle errors, pyflakes, import order, bugbear, numpy rules) over the code and
## the notebooks
lint: $(STAMP)
	$(PY) -m ruff check .

## assignments: student editions (solutions removed) in build/assignments/student/ and the
## autograders beside them, from the instructor sources (otter-grader; see the README)
assignments: $(STAMP)
	$(PY) tests/tools/assignments.py build

## grade: grade one notebook locally, without Docker: make grade NB=path/to/notebook.ipynb
grade: $(STAMP)
	@test -n "$(filter-out notebooks/*.ipynb notebooks/assignments/*.ipynb,$(NB))" || { echo "usage: make grade NB=path/to/notebook.ipynb"; exit 2; }
	@test -f build/assignments/autograder/$(basename $(notdir $(NB))).zip || $(PY) tests/tools/assignments.py build
	$(PY) tests/tools/assignments.py grade $(NB)

## assignments-test: sources score full marks, student editions 0, a wrong answer fails with its
## message; every notebook's papermill variant (one setting changed) changes what it prints
assignments-test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadfile -m classroom tests/classroom

clean:
	rm -rf $(VENV) build
