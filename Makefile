# simplearm-gym: `make demo` sets up and runs the main job, `make test` sets up and runs the tests.
VENV ?= .venv
PY := $(VENV)/bin/python
TASK ?= ButtonUnmaskSwap
EPISODE ?= 3

.PHONY: setup demo test test-fast test-slow lint format bench sweep eval clean

setup:
	bash scripts/setup.sh

demo: setup
	$(VENV)/bin/simplearm demo --task $(TASK) --episode $(EPISODE) --out videos

test: setup
	$(PY) -m pytest -q

# the tests that need no simulator: the memory, the instruction reader, the RoboMME bridge (about a minute)
test-fast: setup
	$(PY) -m pytest -q -m "not slow and not sim"

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: setup
	$(VENV)/bin/ruff format .

test-slow: setup
	$(PY) -m pytest -q -m slow

bench: setup
	$(PY) benchmarks/timing.py

sweep: setup
	$(VENV)/bin/simplearm eval --tasks all --agents nomem memory oracle --split val --seeds 7 --episodes 30 \
		--executor fast --out outputs/sweep_fast.jsonl
	$(VENV)/bin/simplearm eval --tasks all --agents nomem memory oracle --split val --seeds 7 --episodes 30 \
		--executor motion_planning --out outputs/sweep_mp.jsonl
	$(VENV)/bin/simplearm report outputs/sweep_fast.jsonl outputs/sweep_mp.jsonl --out outputs/sweep_report

# the evaluation protocol on some tasks (resumable), then its report: make eval EVAL_TASKS=Counting EVAL_EPISODES=10
EVAL_TASKS ?= Counting
EVAL_EPISODES ?= 10
eval: setup
	$(VENV)/bin/simplearm eval --tasks $(EVAL_TASKS) --agents main --episodes $(EVAL_EPISODES) --out outputs/eval.jsonl
	$(VENV)/bin/simplearm report outputs/eval.jsonl --out outputs/eval_report

clean:
	rm -rf videos outputs .pytest_cache
