# The two commands of the README: `make demo` and `make test`. Both set up .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-lowest lint bench clean docs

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

test: lint
	$(BIN)/mypy
	$(BIN)/python -m pytest -q

# The wheel, installed into a fresh venv, runs the command and the suite's fast part there:
# proves the pip route (the wheel holds every module and data file the suite needs). Its
# dependencies are resolved by uv with lowest-direct, which lowers only the wheel itself (its
# one direct requirement): they come out at their newest versions, so this does not prove
# the floors. Installing the floors is `uv pip install --resolution lowest-direct -r
# pyproject.toml --extra test --extra fem --extra dask`, then the wheel with --no-deps; the
# fast suite passes there but for one test that fails one run in four (CHANGELOG, fifth
# session). CI runs this after `make test`.
LOWEST := .venv-lowest
test-lowest:
	rm -rf $(LOWEST)
	$(PYTHON) -m venv $(LOWEST)
	$(LOWEST)/bin/python -m pip install --quiet uv
	rm -rf build/lib build/bdist.*  # setuptools would pack stale modules left there
	$(LOWEST)/bin/python -m pip wheel --quiet --no-deps --wheel-dir $(LOWEST)/dist .
	$(LOWEST)/bin/python -m uv pip install --quiet --python $(LOWEST)/bin/python \
		--resolution lowest-direct "$$(ls $(LOWEST)/dist/stretchcap-*.whl)[test,fem,dask]"
	cd $(LOWEST) && bin/stretchcap --version && bin/python -m stretchcap --help >/dev/null
	$(LOWEST)/bin/python -m pytest -q -p no:cacheprovider -W ignore -m "not slow"

# The site (docs/conf.py) into build/site; KaTeX's style sheet and fonts from the npm registry,
# the version sphinxcontrib-katex bundles; the gallery reuses one demo run in build/docs-demo.
docs: $(STAMP)
	@command -v npm >/dev/null || { echo "make docs: npm is needed to fetch KaTeX (math); install Node.js" >&2; exit 1; }
	test -f build/katex/node_modules/katex/package.json || npm install --prefix build/katex --no-save --no-audit --no-fund \
		katex@$$($(BIN)/python -c "import sphinxcontrib.katex as k; print(k.katex_version)")
	$(BIN)/sphinx-build -E -W --keep-going -q -b html -d build/docs-doctrees docs build/site

bench: $(STAMP)  # every benchmark to the end, one table of ratios; exit 1 if one failed
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) $(LOWEST) build dist src/*.egg-info .pytest_cache .ruff_cache .hypothesis
