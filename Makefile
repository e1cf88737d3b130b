# borfeo: the two commands of the README, and their pieces.
#   make demo   set up everything, then run the optimizer on the simulated Nikola
#   make test   set up everything, then run every test (pytest + rostest + checks)
SHELL := /bin/bash
EMOTION ?= sadness
TRIALS ?= 30

.PHONY: all setup demo test lint clean

all: test

setup:
	@bash tools/setup.sh

demo: setup
	@bash tools/demo.sh "$(EMOTION)" "$(TRIALS)"

test:
	@BORFEO_WITH_PYFEAT=1 bash tools/setup.sh
	@bash tools/run_tests.sh

lint: setup
	@source tools/env.sh && catkin_lint -W2 --strict --explain "$$BORFEO_WS/src/borfeo"

clean:
	@source tools/paths.sh && rm -rf "$$BORFEO_WS" .cache
