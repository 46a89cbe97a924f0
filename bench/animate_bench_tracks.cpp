// Placeholder: the benchmarks of animate/ (tracks) come with it.
