// Placeholder: the benchmarks of animate/ (growth) come with it.
