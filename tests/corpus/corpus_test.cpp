// The vlab corpus: real cpfg models (../shared/corpus/vlab-cpfg/). Each model's L-system file
// (from the cpfg command line in its `specifications`) either parses and derives its first
// steps, or stops with the error of a feature listed below as not supported yet. A model
// outside the list that fails, or a listed model that fails differently or starts working,
// fails the test: the list is the record of what is left to do.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"

namespace sylva::lsys {
namespace {

namespace fs = std::filesystem;

struct Unsupported {
    const char* model;     // folder/file.l
    const char* error;     // the first error the parser reports today
    const char* feature;   // what is missing
};

// Features of cpfg that a later issue brings; each entry names the first error it causes.
const Unsupported kUnsupported[] = {
    {"10-manuals_10-GettingStarted_01-Lychnis/plant.l", "undefined name 'BR_ANGLE'",
     "view-file functions (func, curve*)"},
    {"10-manuals_11-CPFG_JumpingLamp/lamp.l", "undefined name 'x_motion'",
     "view-file functions (func, curve*)"},
    {"10-manuals_11-CPFG_Ridley/spiral.l", "unknown function 'curveGAL'",
     "view-file functions (func, curve*)"},
    {"10-manuals_11-CPFG_Sedge/female.l", "the strict predecessor must be a single module",
     "multi-module strict predecessors"},
    {"10-manuals_11-CPFG_Sedge/leaf.l", "the strict predecessor must be a single module",
     "multi-module strict predecessors"},
    {"10-manuals_11-CPFG_Sedge/male.l", "the strict predecessor must be a single module",
     "multi-module strict predecessors"},
    {"10-manuals_11-CPFG_Sedge/sedge.l", "'*' is not a module symbol",
     "sub-L-systems and '*' wildcard contexts"},
    {"10-manuals_11-CPFG_TexturedSurfaces/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"10-manuals_15-VlabTools_FernLeaf/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"10-manuals_15-VlabTools_HilbertPanels/fractal.l", "the strict predecessor must be a single module",
     "multi-module strict predecessors"},
    {"10-manuals_15-VlabTools_LeafRandom/leaf.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"10-manuals_15-VlabTools_LilyLeaf/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_02-Mod-vis-3D_06-comp-leaf-perspective/leaf.l", "unknown module '@ '",
     "'@ Tx' written with a space"},
    {"11-CPFG_02-Mod-vis-3D_07-leaf-rnd/leaf.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_02-Mod-vis-3D_09-monopodial-spiral/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_02-Mod-vis-3D_09-monopodial-spiral_09-monopodial-maple/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_02-Mod-vis-3D_11-sympodial-asym/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_03-inverse-modeling_01-herb-lily/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_03-inverse-modeling_03-pallaea/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_03-inverse-modeling_04-paintbrush/plant.l", "unknown function 'func'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_03-inverse-modeling_06-phyllotaxis-ridley/spiral.l", "unknown function 'curveGAL'",
     "view-file functions (func, curve*)"},
    {"11-CPFG_04-Signaling_13-mesotonic-1-signal/acrobasi.l", "the strict predecessor must be a single module",
     "multi-module strict predecessors"},
    {"11-CPFG_04-Signaling_22-insect-realistic/fractal.l", "string values are only allowed in printf-like calls, which Sylva does not support yet",
     "string parameters (@L, printf)"},
    {"11-CPFG_05-Quantitative-info-flow_01-pipe-model/plant.l", "brackets in a context (tree-structured context) are not supported yet",
     "tree-structured contexts"},
    {"11-CPFG_05-Quantitative-info-flow_03-Borcher-Honda/tree.l", "arrays (define: { array ... }) are not supported yet",
     "arrays (define:)"},
    {"11-CPFG_05-Quantitative-info-flow_ShootRoot/tree.l", "arrays (define: { array ... }) are not supported yet",
     "arrays (define:)"},
    {"11-CPFG_06-Enviro-sensitive_patterns/plant.l", "the strict predecessor must be a single module",
     "multi-module strict predecessors"},
};

// The .l files named on the cpfg command lines of a model's specifications file.
std::vector<std::string> lsystemFiles(const fs::path& dir) {
    std::ifstream in(dir / "specifications");
    std::vector<std::string> files;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string w;
        bool cpfg = false;
        while (words >> w) {
            if (w == "cpfg") cpfg = true;
            else if (cpfg && w.size() > 2 && w.compare(w.size() - 2, 2, ".l") == 0 &&
                     std::find(files.begin(), files.end(), w) == files.end())
                files.push_back(w);
        }
    }
    return files;
}

std::vector<std::string> corpusModels() {
    std::vector<std::string> out;
    fs::path root(SYLVA_CORPUS_DIR);
    for (const auto& e : fs::directory_iterator(root))
        if (e.is_directory())
            for (const std::string& f : lsystemFiles(e.path()))
                out.push_back(e.path().filename().string() + "/" + f);
    std::sort(out.begin(), out.end());
    return out;
}

// Derives the model's first steps; returns the first error message, or "" on success.
std::string runModel(const std::string& model, std::string* detail) {
    fs::path file = fs::path(SYLVA_CORPUS_DIR) / model;
    Result<Grammar> g = parseGrammarFile(file);
    if (!g.ok()) return g.diagnostics.front().message;
    DeriveOptions o;
    o.steps = std::min(g.value->derivationLength, 5);
    o.maxModules = 2'000'000;
    o.maxBytes = 512u << 20;
    Result<LString> s = derive(*g.value, o);
    if (!s.ok()) return s.diagnostics.front().message;
    Result<LString> h = applyHomomorphism(*g.value, *s.value, o);
    if (!h.ok()) return h.diagnostics.front().message;
    // The text written for the derived string reads back as the same modules.
    std::string text = toText(*s.value, *g.value);
    std::string again;
    for (const std::string& m : g.value->declaredModules) again += "module: " + m + "\n";
    again += "axiom: " + text + "\n";
    if (s.value->empty()) {
        *detail = "empty string";
        return "";
    }
    Result<Grammar> back = parseGrammarString(again, "roundtrip.lsys");
    if (!back.ok()) return "round trip: " + back.diagnostics.front().message;
    if (toText(back.value->axiom, *back.value) != text) return "round trip changed the string";
    *detail = std::to_string(s.value->size()) + " modules";
    return "";
}

TEST(Corpus, EveryModelRunsOrFailsWithAKnownUnsupportedFeature) {
    std::vector<std::string> models = corpusModels();
    ASSERT_GE(models.size(), 50u) << "corpus at " << SYLVA_CORPUS_DIR;
    std::map<std::string, const Unsupported*> known;
    for (const Unsupported& u : kUnsupported) known[u.model] = &u;
    int ran = 0;
    for (const std::string& m : models) {
        std::string detail;
        std::string err = runModel(m, &detail);
        auto it = known.find(m);
        if (it == known.end()) {
            EXPECT_EQ(err, "") << m << " failed";
            if (err.empty()) ++ran;
        } else {
            EXPECT_NE(err, "") << m << " now runs: remove it from kUnsupported ("
                               << it->second->feature << ")";
            EXPECT_NE(err.find(it->second->error), std::string::npos)
                << m << ": expected the error of " << it->second->feature << " ("
                << it->second->error << "), got: " << err;
        }
    }
    for (const Unsupported& u : kUnsupported)
        EXPECT_NE(std::find(models.begin(), models.end(), u.model), models.end())
            << u.model << " is listed but not in the corpus";
    EXPECT_GE(ran, 29) << "fewer corpus models run than before";
}

}  // namespace
}  // namespace sylva::lsys
