# Benchmarks: see README.md
