# The two commands of the README: `make demo` and `make test`. Both set up .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow test-lowest lint bench clean docs

$(STAMP): pyproject.toml
	test -d $(VENV) || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,fem,dask]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/stretchcap demo --out stretchcap-demo --force

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples

# The fast suite on every core, a test file per worker (--dist loadfile: no module fixture is
# built twice; the session's shared campaigns are built once for all, tests/conftest.py), then
# the timing-sensitive tests (signals, races, the browser) alone. `make test-slow` runs the
# tests marked slow the same way; CI runs both, then the fast suite on the floors.
PYTEST := $(BIN)/python -m pytest -q
XDIST := -n auto --dist loadfile
# Both runs share one folder of built campaigns (STRETCHCAP_TEST_SHARED, tests/conftest.py),
# removed at the end whatever the outcome.
SHARED_TESTS = d=$$(mktemp -d) && export STRETCHCAP_TEST_SHARED=$$d \
	&& trap 'rm -rf "$$d"' EXIT
test: lint
	$(BIN)/mypy
	$(SHARED_TESTS) && $(PYTEST) $(XDIST) -m "not slow and not serial" \
		&& $(PYTEST) -p no:xdist -m "serial and not slow"

test-slow: $(STAMP)
	$(SHARED_TESTS) && $(PYTEST) $(XDIST) -m "slow and not serial" \
		&& $(PYTEST) -p no:xdist -m "slow and serial"

# The declared floors: every requirement of pyproject.toml (the package's and its test, fem
# and dask extras') at the lowest version it allows (uv's lowest-direct resolution; what they
# need in turn at its newest), then the wheel itself, without dependencies, into a fresh venv.
# `uv pip check` proves the wheel's own metadata is met there; then the command and the suite's
# fast part run on the floors, off the wheel (the pip route: it holds every module and data
# file the suite needs). CI runs this after `make test`.
LOWEST := .venv-lowest
UV := $(LOWEST)/bin/python -m uv pip install --quiet --python $(LOWEST)/bin/python
test-lowest:
	rm -rf $(LOWEST)
	$(PYTHON) -m venv $(LOWEST)
	$(LOWEST)/bin/python -m pip install --quiet uv
	rm -rf build/lib build/bdist.*  # setuptools would pack stale modules left there
	$(LOWEST)/bin/python -m pip wheel --quiet --no-deps --wheel-dir $(LOWEST)/dist .
	$(LOWEST)/bin/python -m zipfile -l $(LOWEST)/dist/stretchcap-*.whl | grep -q 'licenses/LICENSE ' \
		|| { echo "make test-lowest: the wheel does not ship LICENSE" >&2; exit 1; }
	$(UV) --resolution lowest-direct -r pyproject.toml --extra test --extra fem --extra dask
	$(UV) --no-deps "$$(ls $(LOWEST)/dist/stretchcap-*.whl)"
	$(LOWEST)/bin/python -m uv pip check --python $(LOWEST)/bin/python
	$(LOWEST)/bin/python -m uv pip list --python $(LOWEST)/bin/python \
		| grep -iE '^(numpy|scipy|pandas|matplotlib|click|rich|opencv-python-headless|pillow|tomlkit|dask|felupe) '
	cd $(LOWEST) && bin/stretchcap --version && bin/python -m stretchcap --help >/dev/null
	$(SHARED_TESTS) \
		&& $(LOWEST)/bin/python -m pytest -q -p no:cacheprovider -W ignore $(XDIST) -m "not slow and not serial" \
		&& $(LOWEST)/bin/python -m pytest -q -p no:cacheprovider -W ignore -p no:xdist -m "serial and not slow"

# The site (docs/conf.py) into build/site; KaTeX's style sheet and fonts from the npm registry,
# the version sphinxcontrib-katex bundles; the gallery shows make demo's stretchcap-demo/ when the
# same code made it, else one demo run into build/docs-demo, reused while the code is the same.
docs: $(STAMP)
	@command -v npm >/dev/null || { echo "make docs: npm is needed to fetch KaTeX (math); install Node.js" >&2; exit 1; }
	test -f build/katex/node_modules/katex/package.json || npm install --prefix build/katex --no-save --no-audit --no-fund \
		katex@$$($(BIN)/python -c "import sphinxcontrib.katex as k; print(k.katex_version)")
	$(BIN)/python docs/notebook_outputs.py  # the notebooks' outputs for the site, when stale
	$(BIN)/sphinx-build -E -W --keep-going -q -b html -d build/docs-doctrees docs build/site

bench: $(STAMP)  # every benchmark to the end, one table of ratios; exit 1 if one failed
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) $(LOWEST) build dist src/*.egg-info .pytest_cache .ruff_cache .hypothesis
