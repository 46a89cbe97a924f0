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

/// A directory that does not exist, so that every relative `#include` fails with a diagnostic
/// instead of reading whatever files happen to be around.
const fs::path& includeDir() {
    static const fs::path dir = [] {
        std::error_code ec;
        fs::path base = fs::temp_directory_path(ec);
        if (ec) base = "/tmp";
        return base / ("sylva-fuzz-no-includes-" + std::to_string(::getpid())) / "missing";
    }();
    return dir;
}

/// Inputs that name device or kernel files could block on reads (`#include /dev/stdin`); they
/// test the operating system, not the parser.
bool namesSpecialFiles(std::string_view text) {
    for (std::string_view p : {"/dev/", "/proc/", "/sys/"}) {
        if (text.find(p) != std::string_view::npos) return true;
    }
    return false;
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
    if (namesSpecialFiles(text)) return -1;  // not added to the corpus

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
