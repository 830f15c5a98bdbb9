# make run: set up .venv, build the FMUs and the SSP, co-simulate the thesis results into out/report.md.
# make test: the same set-up, then the whole test suite on the built FMUs.
# make docs: the documentation site into site/ (make docs-serve: served at http://127.0.0.1:8000).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
BUILT := fmus/.built

STANDALONE := fmus/standalone/.built

.PHONY: run test build standalone docs docs-serve clean

run: $(BUILT)
	$(BIN)/suspension report --out-dir out

test: $(BUILT)
	$(BIN)/python -m pytest

build: $(BUILT)

$(INSTALLED): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[analysis,test,docs]'
	touch $@

# The build writes $(BUILT).d, the rule of $(BUILT) over every file it read (cosim/export/dependencies.py).
$(BUILT): $(INSTALLED)
	$(BIN)/suspension build --dependencies $@
	touch $@

-include $(BUILT).d

# FMUs that carry their own Python, for machines without one (fmus/standalone/)
standalone: $(STANDALONE)

$(STANDALONE): $(INSTALLED)
	$(BIN)/suspension build --standalone --dependencies $@
	touch $@

-include $(STANDALONE).d

# The documentation site (docs/, mkdocs.yml) into site/; the suite builds it too (tests/test_docs.py)
docs: $(BUILT)
	$(BIN)/mkdocs build --strict --site-dir site

docs-serve: $(BUILT)
	$(BIN)/mkdocs serve

clean:
	rm -rf fmus out site
