#pragma once
/// Internal: the module names cpfg predefines, shared by the parser and the text writer.

#include <string>
#include <vector>

namespace sylva::lsys {

/// cpfg's predefined @-modules (cpfg manual section 6), longest first.
const std::vector<std::string>& atModuleNames();

}  // namespace sylva::lsys
