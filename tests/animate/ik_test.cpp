// Placeholder: the tests of animate/ik come with it.
