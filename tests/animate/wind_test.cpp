// Placeholder: the tests of animate/wind come with it.
