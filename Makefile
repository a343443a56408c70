# simplearm-gym: `make demo` sets up and runs the main job, `make test` sets up and runs the tests.
VENV ?= .venv
PY := $(VENV)/bin/python
TASK ?= ButtonUnmaskSwap
EPISODE ?= 3

.PHONY: setup demo test test-slow bench sweep clean

setup:
	bash scripts/setup.sh

demo: setup
	$(VENV)/bin/simplearm demo --task $(TASK) --episode $(EPISODE) --out videos

test: setup
	$(PY) -m pytest -q

test-slow: setup
	$(PY) -m pytest -q -m slow

bench: setup
	$(PY) benchmarks/timing.py

sweep: setup
	$(PY) benchmarks/composer_success.py --executor fast --episodes 30 --out outputs/fast.jsonl
	$(PY) benchmarks/composer_success.py --executor motion_planning --episodes 30 --out outputs/mp.jsonl

clean:
	rm -rf videos outputs .pytest_cache
