# Everything starts from nothing but Python 3.11+ and make.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat pyproject.toml | cksum | cut -d' ' -f1)

.PHONY: install test demo bench clean browser

$(BIN)/python:
	$(PYTHON) -c 'import sys; sys.exit("spikenav needs Python >= 3.11") if sys.version_info < (3, 11) else None'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test,bench]'
	rm -f $(VENV)/.installed-* && touch $@

install: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest

demo: $(STAMP)
	$(BIN)/spikenav demo

bench: $(STAMP)
	$(BIN)/spikenav bench --out bench.json

# Debian's chromium for the browser tests of the report and the viewer (tests/report/test_browser*.py),
# driven by Playwright at /usr/bin/chromium. Needs root (CI runs as root); skipped when present.
browser:
	@if [ -x /usr/bin/chromium ]; then echo "chromium present: $$(/usr/bin/chromium --version 2>/dev/null)"; \
	else (apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium) \
	  || { echo "make browser: could not install Debian's chromium (root needed); the browser tests will skip" >&2; exit 1; }; fi

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache
