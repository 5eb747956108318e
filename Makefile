# Set-up and checks; every target works on a fresh machine (it makes .venv and installs into it).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install test test-fast lint run clean bench zoo docs

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# The CPU wheel of torch lies on disk; installing it first keeps pip from fetching a CUDA build.
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e ".[all,dev]"
	touch $(STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

test: lint
	SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy $(PY) -m pytest -q

# The edit-test loop: no lint, no tests marked slow. `make test` (what CI runs) before committing.
test-fast: $(STAMP)
	SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy $(PY) -m pytest -q -m "not slow"

# The README's generated headline table, from leaderboard/leaderboard.json (a test checks it).
docs: $(STAMP)
	$(PY) -m eval.headline

# The main job: every registered agent on every scenario -> out/leaderboard/LEADERBOARD.md (1-2 min).
run: $(STAMP)
	$(VENV)/bin/segway-leaderboard --out out/leaderboard

# Speed benchmarks side by side with Gymnasium's envs (2-3 min); writes BENCHMARKS.md.
bench: $(STAMP)
	$(PY) -m benchmarks

# Re-train and re-export every zoo agent (agents/zoo/RECIPE.md: about 2-3 h on this 2-core machine).
zoo: $(STAMP)
	$(PY) -m train.zoo

clean:
	rm -rf $(VENV) build *.egg-info
