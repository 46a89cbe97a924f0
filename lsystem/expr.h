#pragma once
/// Internal: compiling expressions and statement blocks to Program bytecode.

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "lsystem/grammar.h"
#include "lsystem/source.h"

namespace sylva::lsys {

/// A span of preprocessed text: [begin, end) of Source::text.
struct Span {
    const Source* src = nullptr;
    size_t begin = 0;
    size_t end = 0;
    std::string_view text() const { return std::string_view(src->text).substr(begin, end - begin); }
    SourceLoc loc(size_t at) const {
        if (src->locs.empty()) return {};
        return src->locs[std::min(at, src->locs.size() - 1)];
    }
    SourceLoc loc() const { return loc(begin); }
};

/// Where names resolve while compiling: formal parameters and locals of a production (the
/// frame), then global variables.
struct Scope {
    enum class Kind {
        Production,  ///< assignments to new names create locals
        Control,     ///< Start/StartEach/EndEach/End: assignments create globals
        Constant,    ///< no variables at all (derivation length, probabilities)
        GlobalsOnly  ///< reads globals, no assignment (axiom parameters)
    };
    Kind kind = Kind::Constant;
    std::vector<std::string> frame;  ///< slot names: formals first, then locals
    std::vector<std::string>* globals = nullptr;
    bool assignsGlobals = false;  ///< set when code writes a global
    bool usesRandom = false;      ///< set when code calls ran, nran or srand
};

/// The result of compiling one expression.
struct Compiled {
    CodeRef code;
    bool constant = false;  ///< no variables and no random calls: `value` holds the result
    double value = 0;
};

/// Where each constant of Program::consts is, by its bit pattern.
using ConstantIndex = std::unordered_map<uint64_t, uint32_t>;

/// Compiles expressions and blocks into `program`, reporting errors to `sink`.
class Compiler {
  public:
    Compiler(Program& program, DiagnosticSink& sink) : program_(program), sink_(sink) {}

    /// Compiles one expression. Returns a code reference that is absent on error.
    Compiled expression(Span span, Scope& scope);

    /// Compiles statements (the text between a block's braces).
    CodeRef block(Span span, Scope& scope);

    /// Evaluates an expression that must be constant; false (with an error) when it is not.
    bool constant(Span span, double& value, const char* what);

    /// Names assigned (`name =`) in `span`, in order of first appearance.
    static std::vector<std::string> assignedNames(std::string_view text);

  private:
    ConstantIndex& constants();
    Program& program_;
    DiagnosticSink& sink_;
    ConstantIndex constants_;
};

}  // namespace sylva::lsys
