// Placeholder: filled by the change that brings track (see animate/CMakeLists.txt).
