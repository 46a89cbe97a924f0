// Placeholder: filled by the change that brings growth (see animate/CMakeLists.txt).
