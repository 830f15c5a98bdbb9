# make run: set up .venv, build the FMUs and the SSP, co-simulate the thesis results into out/report.md.
# make test: the same set-up, then the whole test suite on the built FMUs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
BUILT := fmus/.built
FMU_SOURCES := $(wildcard plant/*.py plant/roads/* actuator/*.py controller/*.py fmu_runtime/*.py fmu_runtime/front/*) \
	$(wildcard cosim/*.py cosim/build/*.py) cosim/runtime/system.py \
	$(wildcard ssp/*.ssd ssp/*.toml) $(wildcard ssp/parameters/*/*.ssv)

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

$(BUILT): $(INSTALLED) $(FMU_SOURCES)
	$(BIN)/suspension build
	touch $@

clean:
	rm -rf fmus out
