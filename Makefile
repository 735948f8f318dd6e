# The commands of the README: `make demo`, `make test` and `make results` (`make test-fast`: the unit tier). Each bootstraps first (a fast no-op when done).
SHELL := /bin/bash
ENV := . ./env.sh
PYTEST_ARGS ?=

RESULTS_DB ?= out/results.sqlite
RESULTS_ARGS ?=

.PHONY: setup demo test test-fast bags results clean

setup:
	@bash scripts/bootstrap.sh

demo: setup
	@$(ENV) && pbd-grasp demo $(DEMO_ARGS)

test: setup
	@$(ENV) && bash scripts/run_tests.sh $(PYTEST_ARGS)

# The fast tier for a developer's answer: lint and the plain modules' tests (test/unit), ~1 min.
test-fast: setup
	@$(ENV) && bash scripts/run_tests.sh -m unit $(PYTEST_ARGS)

bags: setup
	@$(ENV) && pbd-grasp make-bags

# Every experiment of the paper, one report (docs/RESULTS.md); resumes from $(RESULTS_DB).
results: setup
	@$(ENV) && pbd-grasp evaluate all --db $(RESULTS_DB) --out docs/results --report docs/RESULTS.md $(RESULTS_ARGS)

clean:
	rm -rf build install log .stamps env.sh out
