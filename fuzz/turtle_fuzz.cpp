/// libFuzzer target: the input bytes are grammar text, and the derived string goes through the
/// turtle. Parsing, a derivation with small limits (with the turtle's query hook filling ?P ?H
/// ?L ?U between steps), the homomorphism and the interpretation into a Plant must never
/// crash, leak or trip a sanitizer; errors come back as diagnostics. A plant that is built
/// must list every parent bone before its children (turtle/plant.h).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

#include <unistd.h>

#include "lsystem/derive.h"
#include "lsystem/diagnostic.h"
#include "lsystem/parse.h"
#include "turtle/turtle.h"

namespace {

namespace fs = std::filesystem;
using namespace sylva;

/// A folder that does not exist: includes stay inside it (ParseOptions' default), so every
/// `#include` fails with a diagnostic instead of reading files that happen to be around.
const fs::path& includeDir() {
    static const fs::path dir =
        fs::path("/nonexistent-sylva-fuzz-" + std::to_string(::getpid())) / "grammar";
    return dir;
}

size_t formatAll(const std::vector<lsys::Diagnostic>& diagnostics) {
    size_t n = 0;
    for (const lsys::Diagnostic& d : diagnostics) n += lsys::formatDiagnostic(d).size();
    return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    lsys::Result<lsys::Grammar> parsed = lsys::parseGrammarString(text, "fuzz.lsys", includeDir());
    if (!parsed.ok()) {
        formatAll(parsed.diagnostics);
        return 0;
    }
    const lsys::Grammar& grammar = *parsed.value;

    turtle::InterpretOptions turtleOptions;
    turtleOptions.maxSegments = 20000;
    lsys::DeriveOptions options;
    options.steps = std::clamp(grammar.derivationLength, 0, 6);
    options.maxModules = 20000;
    options.maxBytes = 4u << 20;
    options.maxLoopsPerStep = 1'000'000;
    options.threads = 1;
    options.queryHook = turtle::makeQueryHook(grammar, turtleOptions);

    lsys::Result<lsys::LString> derived = lsys::derive(grammar, options);
    if (!derived.ok()) {
        formatAll(derived.diagnostics);
        return 0;
    }
    lsys::Result<lsys::LString> interpreted =
        lsys::applyHomomorphism(grammar, *derived.value, options);
    if (!interpreted.ok()) {
        formatAll(interpreted.diagnostics);
        return 0;
    }
    lsys::Result<turtle::Plant> plant = turtle::interpret(*interpreted.value, grammar, turtleOptions);
    if (!plant.ok()) {
        formatAll(plant.diagnostics);
        return 0;
    }
    // What the interpretation promises (turtle/turtle.h, turtle/plant.h).
    const turtle::Skeleton& sk = plant.value->skeleton;
    for (size_t b = 0; b < sk.parent.size(); ++b)
        if (sk.parent[b] >= 0 && static_cast<size_t>(sk.parent[b]) >= b) std::abort();
    return 0;
}
