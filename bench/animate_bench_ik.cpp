// Placeholder: the benchmarks of animate/ (ik) come with it.
