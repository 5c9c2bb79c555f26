.PHONY: run test bench
run:
	sh scripts/run_all.sh
test:
	sh scripts/test.sh
bench:
	.venv/bin/python benchmarks/run_all.py
