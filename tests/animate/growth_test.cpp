// Placeholder: the tests of animate/growth come with it.
