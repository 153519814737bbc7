# Everything a fresh machine needs: `make demo` and `make test` create .venv and install.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
OUT    ?= flapmech-report

.PHONY: demo test test-serial kernels bench install clean chromium

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/flapmech reproduce --out $(OUT)

# The report test opens report.html in headless Chromium (Debian's package). Installed here when
# missing and we are root; otherwise the test skips and says why. Never fails the build.
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	      || echo "make chromium: could not install chromium; the browser test will be skipped"; \
	  else \
	    echo "make chromium: chromium missing and not root; the browser test will be skipped"; \
	  fi; }

kernels: $(STAMP)
	$(VENV)/bin/flapmech steady > /dev/null
	$(VENV)/bin/flapmech drivetrain > /dev/null

# The kernels are compiled first, in one process; every test and command then loads them from numba's
# cache. On every core (pytest-xdist), a test file's tests on one worker so that its fixtures are built
# once; `make test-serial` runs them all in one process.
test: $(STAMP) chromium kernels
	$(PY) -m pytest -q -n auto --dist loadfile --durations=15

test-serial: $(STAMP) chromium kernels
	$(PY) -m pytest -q --durations=15

# Every benchmark, each printing medians and ratios against its baseline or target (~4 minutes)
bench: $(STAMP)
	$(PY) benchmarks/run.py
	$(PY) benchmarks/drivetrain_bench.py
	$(PY) benchmarks/explore_bench.py
	$(PY) benchmarks/optimize_bench.py --repeats 1
	$(PY) benchmarks/codesign_bench.py
	$(PY) benchmarks/report_bench.py
	$(PY) benchmarks/aero_bench.py
	$(PY) benchmarks/calibrate_bench.py
	$(PY) benchmarks/tolerance_bench.py
	$(PY) benchmarks/battery_bench.py

clean:
	rm -rf $(VENV) $(OUT) build src/*.egg-info .pytest_cache
