/// libFuzzer target: the input bytes are grammar text. Parsing, a bounded derivation, the
/// homomorphism and writing the result must never crash, leak or trip a sanitizer, whatever the
/// input; errors must come back as diagnostics.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "lsystem/derive.h"
#include "lsystem/diagnostic.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"

namespace {

namespace fs = std::filesystem;
using namespace sylva::lsys;

/// A folder that does not exist: includes must stay inside the grammar's folder (the default
/// of ParseOptions), so every `#include`, of `/dev/zero` or `/proc/self/mem` too, fails with a
/// diagnostic before anything is opened.
const fs::path& includeDir() {
    static const fs::path dir =
        fs::path("/nonexistent-sylva-fuzz-" + std::to_string(::getpid())) / "grammar";
    return dir;
}

/// Formats every diagnostic, so that positions and caret lines are exercised too.
size_t formatAll(const std::vector<Diagnostic>& diagnostics) {
    size_t n = 0;
    for (const Diagnostic& d : diagnostics) n += formatDiagnostic(d).size();
    return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    Result<Grammar> parsed = parseGrammarString(text, "fuzz.lsys", includeDir());
    if (!parsed.ok()) {
        formatAll(parsed.diagnostics);
        return 0;
    }
    const Grammar& grammar = *parsed.value;

    DeriveOptions options;
    options.steps = std::clamp(grammar.derivationLength, 0, 6);
    options.maxModules = 20000;
    options.maxBytes = 4u << 20;
    options.maxLoopsPerStep = 1'000'000;
    options.threads = 1;

    Result<LString> derived = derive(grammar, options);
    if (!derived.ok()) {
        formatAll(derived.diagnostics);
        return 0;
    }
    Result<LString> interpreted = applyHomomorphism(grammar, *derived.value, options);
    if (!interpreted.ok()) {
        formatAll(interpreted.diagnostics);
        return 0;
    }
    volatile size_t sink = toText(*interpreted.value, grammar).size() +
                           toJson(*derived.value, grammar).size();
    (void)sink;
    return 0;
}
