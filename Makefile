# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
# Both create .venv in the repository root and install the project into it once; a second run
# skips what is done (the stamp is newer than pyproject.toml).

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.kejia-installed

.PHONY: demo test bench lint clean

$(STAMP): pyproject.toml scripts/setup_system.sh $(wildcard scripts/system.d/*.sh)
	bash scripts/setup_system.sh
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[all]'
	@touch $(STAMP)

# the plan, the case study's scenario 3 symbolically (a second), then the popcorn tree in the
# simulated kitchen (~5 min of CPU here), recorded to demo.mp4. Exit 1 there is the robot failing
# the task (its reason printed, the video written): the demo shows it; bad input (2) stops make.
demo: $(STAMP)
	$(VENV)/bin/kejia plan domains/kitchen.lp domains/instances/popcorn.lp
	$(VENV)/bin/kejia run trees/popcorn.xml --world symbolic --scenario scenarios/scenario3_door_closed_before_put_in.toml
	$(VENV)/bin/kejia run trees/popcorn.xml --world sapien --record demo.mp4 || [ $$? -eq 1 ]

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) bench/planning.py

lint: $(STAMP)
	$(VENV)/bin/ruff check kejia_bt tests bench
	$(VENV)/bin/mypy kejia_bt

clean:
	rm -rf $(VENV) build *.egg-info
