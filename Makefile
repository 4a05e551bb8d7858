# qcar: the two commands on a fresh machine are `make run` and `make test`.
CARGO ?= cargo
OUT ?= out

.PHONY: run paper test lint fmt bench build clean

## run: the main job (for now: reproduce the paper's figures into $(OUT)/paper)
run: paper

## paper: Fig. 2a, 2b, 3, 4a, 4b of Ferdek & Łuczko (2012) as plots, CSV and a claims report
paper:
	$(CARGO) run --release -p qcar -- paper --out $(OUT)/paper

build:
	$(CARGO) build --release --workspace

## test: everything CI runs: the test suite and the lints
test: lint
	$(CARGO) test --workspace --all-targets --all-features
	$(CARGO) test --workspace --doc --all-features

## lint: formatting, clippy with warnings as errors, and rustdoc warnings
lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets --all-features -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --all-features

fmt:
	$(CARGO) fmt --all

## bench: criterion benchmarks of the rig
bench:
	$(CARGO) bench -p qcar-damper

clean:
	$(CARGO) clean
	rm -rf $(OUT)
