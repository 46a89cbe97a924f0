// Placeholder: the tests of animate/track come with it.
