# Two commands on a fresh machine: `make demo` and `make test`.
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.agile-installed
PIP    := $(PY) -m pip install --disable-pip-version-check -q -c constraints.txt

.PHONY: install demo test test-fast lint bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || python3 -m venv $(VENV)
	$(PIP) -e '.[dev,ray,cad]'
	# pymdp is the EFE oracle for the tests; its own pins (numpy<2 era) are ignored on purpose.
	$(PIP) --no-deps inferactively-pymdp==0.0.7.1
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/agile demo

# The whole suite plus the linter and the type check of the core (what CI runs).
test: $(STAMP) lint
	$(PY) -m pytest -q -n 2

# The inner loop: everything but the tests marked slow.
test-fast: $(STAMP)
	$(PY) -m pytest -q -n 2 -m "not slow"

lint: $(STAMP)
	$(VENV)/bin/ruff check agile_core plugins tests benchmarks
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PIP) -e '.[dev,bench]'
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) out *.egg-info
