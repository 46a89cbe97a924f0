// Placeholder: filled by the change that brings wind (see animate/CMakeLists.txt).
