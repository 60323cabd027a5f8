# Benchmarks land here (Google Benchmark).
