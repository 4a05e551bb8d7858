# qcar: the two commands on a fresh machine are `make run` and `make test`.
CARGO ?= cargo
OUT ?= out

.PHONY: error-corpus run paper fit fmu tune lint-diffsol bench-tune bench-response curves test test-viewers test-viewers-rerun test-viewers-foxglove viewer-figures test-foxglove-if-available lint fmt bench bench-criterion bench-system bench-cvode build clean

## run: the main job: the hard-vs-soft batch (twin-tube tunings and linear equivalents on the
## ISO class C road, the speed bump and the EUSAMA rig); prints its summary table
run:
	$(CARGO) run --release -p qcar -- batch scenarios/batch_hard_vs_soft.json --out $(OUT)/hard_vs_soft
	@cat $(OUT)/hard_vs_soft/summary.md
	@echo "files: $(OUT)/hard_vs_soft/ (results.csv, results.json, summary.md, tradeoff.svg/.png, timeseries_<road>.png/.svg, cases/)"

## paper: Fig. 2a, 2b, 3, 4a, 4b of Ferdek & Łuczko (2012) as plots, CSV and a claims report
paper:
	$(CARGO) run --release -p qcar -- paper --out $(OUT)/paper

## fit: `qcar fit` on the shipped synthetic dyno data (the `hard` tuning, started from `soft`),
## one run held out; writes the fitted damper file, report.md and plots
fit:
	$(CARGO) run --release -p qcar -- fit scenarios/dyno/fit_hard.json --out $(OUT)/fit_hard --holdout v052
	@echo "files: $(OUT)/fit_hard/ (hard_fitted.json, report.md, report.json, loops_*.png, peaks.png, run_*.csv)"

## tune: `qcar tune` on the shipped study (the golden car's twin-tube on the ISO class C road,
## a speed bump and the EUSAMA rig, driver only and laden; 5 variables, 13 generations of 24):
## writes the front, the Pareto tunings as damper files, the knee's sensitivities and
## robustness, the release check and summary.md (about a minute on 2 cores)
tune:
	$(CARGO) run --release -p qcar -- tune scenarios/tune_golden_car.json --out $(OUT)/tune_golden_car
	@cat $(OUT)/tune_golden_car/summary.md | head -20
	@echo "files: $(OUT)/tune_golden_car/ (summary.md, evaluations.csv, pareto.csv, pareto.json, pareto/, sensitivity.json/.png, robustness.json, release.json, front.png, fv.png, state.json)"

## fmu: the `hard` twin-tube as an FMI 2.0 Co-Simulation FMU (out/fmu/hard.fmu), and the
## python quarter car of tests/tools/fmu_check.py around it in fmpy on the speed bump
## (docs/fmu.md; needs `python3 -m pip install fmpy==0.3.32`)
fmu:
	$(CARGO) build --release -p qcar -p qcar-fmu
	target/release/qcar fmu scenarios/dampers/hard.json --out $(OUT)/fmu/hard.fmu
	target/release/qcar run scenarios/speed_bump_10ms.json --no-mcap --out $(OUT)/fmu/speed_bump_10ms
	@python3 tests/tools/fmu_check.py quarter-car $(OUT)/fmu/hard.fmu \
	  $(OUT)/fmu/speed_bump_10ms/scenario.resolved.json 0.0005 \
	  | python3 -c "import json,sys; h=json.load(sys.stdin); \
	    m=json.load(open('$(OUT)/fmu/speed_bump_10ms/metrics.json')); \
	    [print(f'{k}: qcar run {m[k]:.6f}, fmpy quarter car around the FMU {h[k]:.6f}') \
	     for k in ('accel_wk_rms_m_s2', 'tyre_load_rms_ratio')]"

## curves: the curves engineers read: the CVP test of the shipped dampers (the twin-tube
## tunings and their linear and piecewise equivalents, exported as map dampers) and the
## frequency response of the golden car with the hard and the soft tuning -> out/curves/
curves:
	$(CARGO) build --release -p qcar
	target/release/qcar fv scenarios/dampers/hard.json scenarios/dampers/medium.json \
	  scenarios/dampers/soft.json scenarios/dampers/hard_linear.json \
	  scenarios/dampers/hard_asymmetric.json --export map,csv,chrono --out $(OUT)/curves/fv
	target/release/qcar response scenarios/eusama.json --damper scenarios/dampers/hard.json \
	  --damper scenarios/dampers/soft.json --out $(OUT)/curves/response
	target/release/qcar run scenarios/speed_bump_10ms.json --plot --no-mcap \
	  --csv $(OUT)/curves/speed_bump_10ms.csv --out $(OUT)/curves/speed_bump_10ms
	@echo "files: $(OUT)/curves/ (fv/: fv.csv, fv.json, cvp.png, loops.png, *_cvp_map.json/.csv, *_chrono_shock.json; response/: response.csv, response.json, response.png; speed_bump_10ms/timeseries.png)"

## bench-response: the default sweep of `qcar response` (3 amplitudes x 30 frequencies) on
## the shipped twin-tube car (speed bump scenario, hard tuning), 1 and 2 threads: wall and CPU
## time of the whole command
bench-response:
	$(CARGO) build --release -p qcar
	@for t in 1 2; do \
	  /usr/bin/time -f "threads $$t: wall %e s, CPU %U s (3 amplitudes x 30 frequencies)" \
	    env RAYON_NUM_THREADS=$$t target/release/qcar response scenarios/speed_bump_10ms.json \
	    --out $(OUT)/bench_response_$$t > /dev/null 2> $(OUT)/bench_response_$$t.log; \
	  tail -1 $(OUT)/bench_response_$$t.log; done

## bench-tune: the shipped study's throughput on 1 and 2 threads (wall and CPU time of the
## whole `qcar tune` command, evaluations per second), then the study at seeds 1, 2 and 3
## (`--seeds`) and how far their fronts differ (hypervolume spread); docs/tune.md, Speed
bench-tune:
	$(CARGO) build --release -p qcar
	@for t in 1 2; do rm -rf $(OUT)/bench_tune_$$t; \
	  /usr/bin/time -f "threads $$t: wall %e s, CPU %U s (315 candidates x 3 scenarios x 2 load cases)" \
	    env RAYON_NUM_THREADS=$$t target/release/qcar tune scenarios/tune_golden_car.json \
	    --out $(OUT)/bench_tune_$$t > /dev/null 2> $(OUT)/bench_tune_$$t.log; \
	  tail -1 $(OUT)/bench_tune_$$t.log; done
	@rm -rf $(OUT)/bench_tune_seeds
	@target/release/qcar tune scenarios/tune_golden_car.json --seeds 1,2,3 \
	  --out $(OUT)/bench_tune_seeds 2> /dev/null | tail -2

## error-corpus: every error message, help text and exit code of `qcar` (448 cases:
## tools/error_corpus/) of the binary OLD and of the working tree's release build compared;
## prints the cases that differ (docs/reliability.md, Error messages). OLD: e.g. a copy of
## target/release/qcar built before a change
error-corpus:
	@if [ -z "$(OLD)" ]; then echo "usage: make error-corpus OLD=path/to/older/qcar" >&2; exit 2; fi
	$(CARGO) build --release -p qcar
	tools/error_corpus/compare.sh "$(OLD)" target/release/qcar

build:
	$(CARGO) build --release --workspace

## test: everything CI runs: the format check, the test suite and the lints of `make lint`.
## The lints run inside the test build (tools/lint_in_build.sh as cargo's workspace wrapper:
## clippy's driver with `-D warnings` compiles each of our crates, all targets and features,
## and rustdoc with `-D warnings` documents its libraries and binaries against the dependencies
## the build compiled), so that the dependencies are compiled once instead of also checked for
## clippy and rustdoc (docs/build.md). The criterion benchmarks and the report generators of
## crates/bench are compiled and linted, not run: `make bench-criterion` and `make bench` run them.
LINTED = RUSTC_WORKSPACE_WRAPPER=$(CURDIR)/tools/lint_in_build.sh
test:
	$(CARGO) fmt --all -- --check
	$(LINTED) $(CARGO) test --workspace --all-targets --all-features --no-run
	$(LINTED) $(CARGO) test --workspace --lib --bins --tests --examples --all-features
	$(LINTED) $(CARGO) test --workspace --doc --all-features
	@$(MAKE) --no-print-directory test-foxglove-if-available

## test-foxglove-if-available: the Foxglove check, after the cargo tests of `make test` (CI:
## .ci/run installs chromium and runs `npm ci` first). SKIP with a message only when node,
## Chromium or tests/viewers/foxglove/node_modules is missing (it runs no `npm ci` itself);
## fails when the check fails
test-foxglove-if-available:
	@if ! command -v node >/dev/null 2>&1; then \
	  echo "SKIP: foxglove check: node not installed"; \
	elif [ ! -x "$${CHROMIUM:-/usr/bin/chromium}" ]; then \
	  echo "SKIP: foxglove check: no Chromium at $${CHROMIUM:-/usr/bin/chromium} (as root: apt-get install -y chromium)"; \
	elif [ ! -d tests/viewers/foxglove/node_modules ]; then \
	  echo "SKIP: foxglove check: no tests/viewers/foxglove/node_modules (npm ci --prefix tests/viewers/foxglove)"; \
	else \
	  bin="$${CARGO_TARGET_DIR:-target}/debug/qcar"; \
	  if [ -x "$$bin" ]; then export QCAR_BIN="$$(cd "$$(dirname "$$bin")" && pwd)/qcar"; fi; \
	  $(MAKE) --no-print-directory test-viewers-foxglove; \
	fi

## test-viewers: every viewer check, on the four kinds of log (the ISO class C road, the kerb
## strike's obstacle course, the EUSAMA plate and a killed-then-recovered road run):
##   1. the tests/viewers.rs tests (also in `make test`): tests/viewers/rerun_check.py reads
##      each log with rerun's MCAP reader (the road ahead of the wheel in every /scene update,
##      the plate, the course frame-locked, the summary or kill note at the end) and its
##      rerun recording (tools/mcap_to_rrd.py) back with rerun-sdk's RrdReader (entities,
##      rows, units, sim_time range, the blueprint's views, time ranges, legends, heights);
##   2. test-viewers-rerun: the recordings in the real rerun viewer, with screenshots;
##   3. test-viewers-foxglove on the four logs (`make test` runs two of them).
## (the workspace's feature set, as `make test` builds it, so that after `make test` nothing is
## compiled again; the Foxglove check uses the qcar that test built)
test-viewers:
	$(CARGO) test --workspace --exclude qcar-bench --all-features --test tests viewers -- --nocapture
	@$(MAKE) --no-print-directory test-viewers-rerun
	@QCAR_BIN="$$(cd "$${CARGO_TARGET_DIR:-target}/debug" && pwd)/qcar" $(MAKE) --no-print-directory \
	  test-viewers-foxglove FOXGLOVE_LOGS="scenarios/kerb_strike.json scenarios/iso_c_20ms.json scenarios/eusama.json killed"

## test-viewers-rerun: the rerun recordings of rerun_check.py's logs (out/rerun_check/) opened in
## the real rerun viewer, headless (tests/viewers/rerun_screenshot.py: its views present with no
## report, the time after a seek), with screenshots at open, after play and after a seek back:
## out/rerun_<log>_{open,play,seek}.png. Needs rerun-sdk and a Vulkan driver (as root: apt-get
## install -y mesa-vulkan-drivers); skipped with a message without them. About 12 s a log.
test-viewers-rerun:
	@if ! python3 -c "import rerun" >/dev/null 2>&1; then \
	  echo "SKIP: rerun viewer check: rerun-sdk not installed (python3 -m pip install rerun-sdk==0.46.1)"; \
	elif ! ls /usr/share/vulkan/icd.d/*.json >/dev/null 2>&1; then \
	  echo "SKIP: rerun viewer check: no Vulkan driver (as root: apt-get install -y mesa-vulkan-drivers)"; \
	else \
	  set -e; $(CARGO) build -q --workspace --exclude qcar-bench --all-features --profile test --bin qcar; \
	  bin="$${CARGO_TARGET_DIR:-target}/debug/qcar"; \
	  python3 tests/viewers/rerun_check.py "$$bin" out/rerun_check; \
	  for log in iso_c_20ms/iso_c_20ms kerb_strike/kerb_strike eusama/eusama killed/o/killed; do \
	    python3 tests/viewers/rerun_screenshot.py out/rerun_check/$$log.rrd out/rerun_$$(basename $$log) \
	      2>/dev/null | grep -v "^ok  "; \
	  done; \
	fi

## viewer-figures: docs/figures/foxglove_views.png and rerun_views.png, the screenshots of
## `make test-viewers` on the four logs (at open, after play, after a seek back) as two grids
## (tools/contact_sheet.py, Pillow); docs/figures/rerun_iso_c_20ms.png, one of them in full
viewer-figures:
	FOXGLOVE_FIGURES=1 $(MAKE) --no-print-directory test-viewers
	python3 tools/contact_sheet.py docs/figures/foxglove_views.png 640 \
	  $(foreach l,kerb_strike iso_c_20ms eusama killed,"$(l)=out/foxglove_$(l)_open.png,out/foxglove_$(l)_play.png,out/foxglove_$(l).png")
	python3 tools/contact_sheet.py docs/figures/rerun_views.png 640 \
	  $(foreach l,kerb_strike iso_c_20ms eusama killed,"$(l)=out/rerun_$(l)_open.png,out/rerun_$(l)_play.png,out/rerun_$(l)_seek.png")
	cp out/rerun_iso_c_20ms_seek.png docs/figures/rerun_iso_c_20ms.png

## test-viewers-foxglove: logs opened in the Foxglove app itself (headless Chromium,
## @foxglove/studio-base 1.48.0) with docs/foxglove-layout.json, checked as a user sees them
## (tests/viewers/foxglove_check.mjs: topics, no problems, every plot's series, the 3D car and
## the road ahead, the course or the plate after a seek back, the /tf frames, the summary or
## the kill note at the end): FOXGLOVE_LOGS, scenarios or `killed` (a killed-then-recovered ISO
## road run); about 15 to 25 s a log. Screenshots out/foxglove_<log>.png (after the seek back) and _end.png.
## `make test` and CI check the kerb strike and the killed run (test-foxglove-if-available): the
## ISO road is the killed run's road, the EUSAMA plate is checked on the log by rerun_check.py.
## Runs `npm ci` in tests/viewers/foxglove on first use; skipped with a message without
## node/npm, without Chromium (as root: apt-get install -y chromium) or when the npm packages
## cannot be installed
FOXGLOVE_LOGS ?= scenarios/kerb_strike.json killed
test-viewers-foxglove:
	@if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then \
	  echo "SKIP: foxglove check: node/npm not installed"; \
	elif [ ! -x "$${CHROMIUM:-/usr/bin/chromium}" ]; then \
	  echo "SKIP: foxglove check: no Chromium at $${CHROMIUM:-/usr/bin/chromium} (as root: apt-get install -y chromium)"; \
	else \
	  [ -d tests/viewers/foxglove/node_modules ] || (cd tests/viewers/foxglove && npm ci --no-audit --no-fund) || true; \
	  set -e; for log in $(FOXGLOVE_LOGS); do \
	    if [ "$$log" = killed ]; then a=--killed; else a="--scenario $$log"; fi; \
	    nice -n 10 node tests/viewers/foxglove_check.mjs $$a; \
	  done; \
	fi

## lint: formatting, clippy with warnings as errors, and rustdoc warnings (in the test profile:
## the proc macros and build scripts, the C of the compressors among them, are then built once
## for the lints and the tests)
lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --profile test --workspace --all-targets -- -D warnings
	@# the binary's module (cli/) first: its pages take the library's place in target/doc/qcar
	@# (one name), which the workspace's documentation below writes again
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --profile test -p qcar --bin qcar --no-deps
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --profile test --workspace --no-deps

## lint-diffsol: clippy on the damper crate with diffsol's methods (the adapter
## `ode/diffsol_adapter.rs`, which `make lint` does not see: it lints the default features, so
## that it checks neither diffsol nor faer and its GEMM kernels, some 85 CPU-seconds;
## docs/build.md). `make test` builds and runs diffsol's tests (`--all-features`).
lint-diffsol:
	$(CARGO) clippy --profile test -p qcar-damper --all-targets --features diffsol -- -D warnings

fmt:
	$(CARGO) fmt --all

## bench: the work-precision benchmark (every method and SUNDIALS CVODE, rig and quarter car):
## a few minutes; regenerates docs/performance.md and docs/perf/ (not part of `make test`)
bench:
	CARGO=$(CARGO) benches/work_precision.sh

## bench-criterion: criterion benchmarks of the rig, the quarter car (ISO road, rapier kerb)
## and a batch
bench-criterion:
	$(CARGO) bench --workspace --all-features --benches

## bench-system: the system-level targets of the performance issue (batch efficiency and
## bit-identical results, linear scaling, a one-hour drive with the MCAP log, the rapier kerb),
## measured in one run (2–5 minutes: five one-hour drives) and written to target/bench/system.md.
## `make bench-system BASELINE=COMMIT` also runs the shipped study with COMMIT's `qcar` (built in
## a worktree, target/baseline/, on first use) in turn with this one: the tune ratio of issue 29
bench-system:
	$(CARGO) build --release -p qcar --bin qcar
	@if [ -n "$(BASELINE)" ]; then set -e; \
	  want=$$(git rev-parse --verify "$(BASELINE)^{commit}"); \
	  have=$$(git -C target/baseline/src rev-parse HEAD 2>/dev/null || true); \
	  if [ "$$want" != "$$have" ]; then rm -rf target/baseline; git worktree prune; \
	    git worktree add -q --detach target/baseline/src "$$want"; fi; \
	  CARGO_TARGET_DIR="$(CURDIR)/target/baseline/target" $(CARGO) build -q --release -p qcar \
	    --bin qcar --manifest-path target/baseline/src/Cargo.toml; fi
	$(CARGO) run --release -p qcar-bench --features diffsol --example system_perf -- --out target/bench/system.md $(if $(BASELINE),--baseline target/baseline/target/release/qcar --baseline-name $(BASELINE)) $(SYSTEM_PERF_ARGS)

## bench-cvode: builds the SUNDIALS CVODE peer (benches/cvode/, installs libsundials-dev when
## root), checks it solves the same equations as the Rust model, prints the first timing table
bench-cvode:
	CARGO=$(CARGO) benches/cvode/check.sh table

clean:
	$(CARGO) clean
	rm -rf $(OUT)
