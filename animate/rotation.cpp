// Placeholder: filled by the change that brings rotation (see animate/CMakeLists.txt).
