// Placeholder: the tests of animate/skin come with it.
