// Placeholder: filled by the change that brings ik (see animate/CMakeLists.txt).
