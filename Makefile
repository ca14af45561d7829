# The two set-up commands of the README: `make run` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed-stamp
JS_TESTS := $(wildcard protocol/js/tests/*.test.mjs) $(wildcard client/tests/*.test.mjs)
E2E_TESTS := $(wildcard tests/e2e/*.test.mjs)
CLIENT_DEPS := client/node_modules/.installed-stamp

.PHONY: run test lint typecheck test-py test-js test-e2e client bench clean

$(INSTALLED): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test,bench]'
	touch $@

$(CLIENT_DEPS): client/package-lock.json
	cd client && npm ci --no-audit --no-fund
	touch $@

# The browser client (Vite): client/dist, which the server serves at / and /dashboard/.
client: $(CLIENT_DEPS)
	cd client && npm run --silent build

run: $(INSTALLED) client
	$(BIN)/softroom serve

test: lint test-py test-js test-e2e

lint: $(INSTALLED)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# The type checker on wire (pyproject's [tool.mypy]); rooms and web join once their errors are fixed.
typecheck: $(INSTALLED)
	$(BIN)/mypy protocol/python/wire

test-py: $(INSTALLED)
	$(BIN)/pytest

test-js:
ifneq ($(JS_TESTS),)
	node --test $(JS_TESTS)
endif

# Headless Chromium against a real server; screenshots and figures in test-artifacts/e2e/.
test-e2e: $(INSTALLED) client
ifneq ($(E2E_TESTS),)
	node --test --test-concurrency=1 $(E2E_TESTS)
endif

bench: $(INSTALLED)
	$(BIN)/softroom bench engine --out bench-out

clean:
	rm -rf $(VENV) bench-out .pytest_cache .ruff_cache client/node_modules client/dist test-artifacts
