// Placeholder: the tests of animate/rig come with it.
