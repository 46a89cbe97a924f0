// Placeholder: the tests of animate/pose come with it.
