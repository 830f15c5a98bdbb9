# make run: set up .venv, build the FMUs and the SSP, co-simulate the thesis results into out/report.md.
# make test: the same set-up, then the whole test suite on the built FMUs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
BUILT := fmus/.built

.PHONY: run test build clean

run: $(BUILT)
	$(BIN)/suspension report --out-dir out

test: $(BUILT)
	$(BIN)/python -m pytest

build: $(BUILT)

$(INSTALLED): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[analysis,test]'
	touch $@

# The build writes $(BUILT).d, the rule of $(BUILT) over every file it read (cosim/export/dependencies.py).
$(BUILT): $(INSTALLED)
	$(BIN)/suspension build --dependencies $@
	touch $@

-include $(BUILT).d

clean:
	rm -rf fmus out
