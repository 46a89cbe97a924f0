// Placeholder: the tests of animate/rotation come with it.
