// Placeholder: the benchmarks of animate/ come with it.
